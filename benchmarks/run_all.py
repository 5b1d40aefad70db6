"""Run every ``benchmarks/bench_*.py`` and print one combined JSON object.

Each benchmark module's ``main()`` returns a dict; the output maps the
module name (without the ``bench_`` prefix) to it.
"""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path


def main() -> dict:
    results = {}
    for path in sorted(Path(__file__).parent.glob("bench_*.py")):
        spec = importlib.util.spec_from_file_location(path.stem, path)
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        results[path.stem.removeprefix("bench_")] = module.main()
    return results


if __name__ == "__main__":
    print(json.dumps(main(), indent=2))
