"""Run every ``benchmarks/bench_*.py`` and print one combined JSON object.

Each benchmark module's ``main()`` returns a dict; the output maps the
module name (without the ``bench_`` prefix) to it.  Each result is also
written to stderr as one JSON line when its benchmark ends, so that a long
run shows its progress and keeps what it measured if a later benchmark fails.
Names given on the command line (``stages demo``) run only those benchmarks.
"""

from __future__ import annotations

import importlib.util
import json
import sys
import time
from pathlib import Path


def main(names: list[str] | None = None) -> dict:
    paths = sorted(Path(__file__).parent.glob("bench_*.py"))
    known = [p.stem.removeprefix("bench_") for p in paths]
    unknown = sorted(set(names or ()) - set(known))
    if unknown:
        raise SystemExit(f"benchmarks: unknown {', '.join(unknown)}; known: {', '.join(known)}")
    results = {}
    for path, name in zip(paths, known, strict=True):
        if names and name not in names:
            continue
        spec = importlib.util.spec_from_file_location(path.stem, path)
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        start = time.perf_counter()
        results[name] = module.main()
        print(json.dumps({"benchmark": name, "seconds": round(time.perf_counter() - start, 1),
                          "result": results[name]}), file=sys.stderr, flush=True)
    return results


if __name__ == "__main__":
    print(json.dumps(main(sys.argv[1:]), indent=2))
