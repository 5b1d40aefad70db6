"""Every benchmark script can be run by ``make bench`` (``benchmarks/run_all.py``)."""

import ast
from pathlib import Path

import pytest

SCRIPTS = sorted((Path(__file__).parent.parent / "benchmarks").glob("bench_*.py"))


def test_there_are_benchmarks():
    assert len(SCRIPTS) >= 10


@pytest.mark.parametrize("script", SCRIPTS, ids=lambda p: p.stem)
def test_a_benchmark_has_a_main_without_required_arguments(script):
    """``run_all`` calls ``main()`` of every script and prints what it returns."""
    tree = ast.parse(script.read_text())
    mains = [node for node in tree.body if isinstance(node, ast.FunctionDef)
             and node.name == "main"]
    assert len(mains) == 1, f"{script.name}: no top-level main()"
    args = mains[0].args
    assert len(args.defaults) == len(args.posonlyargs) + len(args.args)
    assert all(default is not None for default in args.kw_defaults)
