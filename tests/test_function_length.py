"""Short functions: none in the package is longer than 90 lines (docstring included)."""

import ast
from pathlib import Path

import ergoloc

LIMIT = 90


def test_no_function_is_longer_than_the_limit():
    long = []
    for path in sorted(Path(ergoloc.__file__).parent.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                length = node.end_lineno - node.lineno + 1
                if length > LIMIT:
                    long.append(f"{path.name}:{node.lineno} {node.name} ({length} lines)")
    assert not long, long
