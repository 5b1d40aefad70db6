"""Writing scenario tables as TOML text (the standard library only reads TOML).

Covers what a scenario holds: strings, booleans, integers, floats, lists of
numbers or of number lists, nested tables and arrays of tables.  Floats are
written with ``repr``, so reading the text back gives the same values.

Recommended import::

    from ergoloc.experiments.tomlfile import dumps
"""

from __future__ import annotations

import json
import math


def _value(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            raise ValueError(f"value: TOML scenario values must be finite, got {value}")
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)
    if isinstance(value, list | tuple):
        return "[" + ", ".join(_value(v) for v in value) + "]"
    raise TypeError(f"value: cannot write {type(value).__name__} as TOML")


def _is_table_array(value) -> bool:
    return isinstance(value, list) and bool(value) and all(isinstance(v, dict) for v in value)


def _table(data: dict, path: str, lines: list[str]) -> None:
    for key, value in data.items():
        if not (isinstance(value, dict) or _is_table_array(value)):
            lines.append(f"{key} = {_value(value)}")
    for key, value in data.items():
        name = f"{path}.{key}" if path else key
        if isinstance(value, dict):
            lines += ["", f"[{name}]"]
            _table(value, name, lines)
        elif _is_table_array(value):
            for item in value:
                lines += ["", f"[[{name}]]"]
                _table(item, name, lines)


def dumps(data: dict, header: str = "") -> str:
    """TOML text of a table; ``header`` lines become leading comments."""
    lines = [f"# {line}" if line else "#" for line in header.splitlines()]
    _table(data, "", lines)
    return "\n".join(lines).lstrip("\n") + "\n"
