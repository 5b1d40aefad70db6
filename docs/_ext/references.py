"""MkDocs hook: the scenario and command-line references, rendered from the code at build time.

A page holding the comment ``<!-- generated: scenario reference -->`` gets
the tables of every scenario section, rendered from the JSON schema that
``ergoloc schema`` prints (descriptions, types, bounds, defaults), plus the
keys of the free-form option tables as the package checks them.  A page
holding ``<!-- generated: command line reference -->`` gets every command of
the typer application with its usage and the help record of each option, as
``--help`` shows it.  Nothing is copied by hand, so neither page can drift
from the code.
"""

from __future__ import annotations

import json
import re

SCENARIO_MARKER = "<!-- generated: scenario reference -->"
CLI_MARKER = "<!-- generated: command line reference -->"
SECTIONS = ("domain", "objects", "robot", "sensor", "explore", "localize", "faults", "ergodic")


def on_page_markdown(markdown, page, config, files):
    if SCENARIO_MARKER in markdown:
        markdown = markdown.replace(SCENARIO_MARKER, scenario_reference())
    if CLI_MARKER in markdown:
        markdown = markdown.replace(CLI_MARKER, cli_reference())
    return markdown


# --- scenario files -----------------------------------------------------------------------------
def scenario_reference() -> str:
    """Markdown tables of every section of a scenario file."""
    from ergoloc.experiments.scenario import scenario_json_schema

    schema = scenario_json_schema()
    defs = schema["$defs"]
    out = ["## Top level", "", _table(schema, defs)]
    for key in SECTIONS:
        prop = schema["properties"][key]
        if key == "objects":
            out += _objects(prop, defs)
            continue
        table = defs[_ref(_without_null(prop))]
        out += [f"## `[{key}]`", "", _text(table.get("description", "")), "", _table(table, defs)]
        for name, sub in table["properties"].items():
            if "properties" in sub:
                out += [f"### `[{key}.{name}]`", "", _text(sub["description"]), "",
                        _table(sub, defs)]
        if key == "robot":
            out += _robot_options()
        elif key == "explore":
            out += _learner_options()
    return "\n".join(out)


def _objects(prop: dict, defs: dict) -> list[str]:
    out = ["## `[[objects]]`", "", _text(prop["description"]),
           "Each entry is a table whose `shape` selects one of the kinds below.", ""]
    for choice in prop["items"]["oneOf"]:
        table = defs[_ref(choice)]
        kind = table["properties"]["shape"]["const"]
        out += [f"### `shape = \"{kind}\"`", "", _text(table.get("description", "")), "",
                _table(table, defs, skip=("shape",))]
    return out


def _robot_options() -> list[str]:
    from ergoloc.experiments.options import robot_class, robot_options
    from ergoloc.names import BACKENDS

    out = ["### `[robot.options]` by backend", "",
           "The keys each backend accepts: the parameters of its robot class that the "
           "scenario does not already set.  A key marked *table* takes a sub-table with the "
           "keys listed.", "", "| backend | keys |", "|---|---|"]
    for backend in BACKENDS:
        accepted = robot_options(backend)
        if not accepted:
            out.append(f"| `{backend}` | none |")
            continue
        cls = robot_class(backend)
        keys = ", ".join(f"`{k}`" if sub is None else
                         f"`{k}` (*table*: {', '.join(f'`{s}`' for s in sub)})"
                         for k, sub in accepted.items())
        out.append(f"| `{backend}` | {keys}; see [`{cls.__name__}`][{_path(cls)}] |")
    return out + [""]


def _learner_options() -> list[str]:
    from ergoloc.experiments.options import SUPPLIED_TO_LEARNER
    from ergoloc.models import LEARNERS, learner_parameters

    out = ["### `[explore.learner_options]` by learner", "",
           "The keys each learner accepts: its estimator parameters, less those a run sets.",
           "", "| learner | keys |", "|---|---|"]
    for name, cls in LEARNERS.items():
        keys = ", ".join(f"`{p}`" for p in learner_parameters(name)
                         if p not in SUPPLIED_TO_LEARNER)
        out.append(f"| `{name}` | {keys}; see [`{cls.__name__}`][{_path(cls)}] |")
    return out + [""]


def _path(cls: type) -> str:
    return f"{cls.__module__}.{cls.__qualname__}"


def _table(table: dict, defs: dict, skip: tuple[str, ...] = ()) -> str:
    required = set(table.get("required", ()))
    rows = ["| key | type | default | description |", "|---|---|---|---|"]
    for key, prop in table["properties"].items():
        if key in skip:
            continue
        if key in required:
            default = "required"
        elif prop.get("default") is not None:
            default = f"`{_toml(prop['default'])}`"
        elif _type(prop, defs) == "table":
            default = "empty"
        else:
            default = "optional"
        rows.append(f"| `{key}` | {_type(prop, defs)} | {default} | "
                    f"{_cell(prop.get('description', ''))} |")
    return "\n".join(rows) + "\n"


def _type(prop: dict, defs: dict) -> str:
    """A short reading of a property's JSON schema type, with its bounds."""
    prop = _without_null(prop)
    if "$ref" in prop:
        name = _ref(prop)
        section = next((k for k in SECTIONS if name.lower().startswith(k)), None)
        return f"[table](#{section})" if section else "table"
    if "anyOf" in prop:
        return " or ".join(_type(p, defs) for p in prop["anyOf"])
    if "oneOf" in prop:
        return "table"
    if "enum" in prop:
        return "one of " + ", ".join(f'`"{v}"`' for v in prop["enum"])
    if "const" in prop:
        return f'`"{prop["const"]}"`'
    kind = prop.get("type")
    if kind == "array":
        if "prefixItems" in prop:
            return f"{len(prop['prefixItems'])} {_plural(prop['prefixItems'][0], defs)}"
        if "items" in prop:
            return f"list of {_plural(prop['items'], defs)}"
        return "list"
    names = {"number": "number", "integer": "integer", "string": "string",
             "boolean": "boolean", "object": "table"}
    return names.get(kind, "any") + _bounds(prop)


def _plural(prop: dict, defs: dict) -> str:
    single = _type(prop, defs)
    plurals = {"number": "numbers", "integer": "integers", "string": "strings"}
    return plurals.get(single, single if single.startswith("list") else f"{single}s")


def _bounds(prop: dict) -> str:
    signs = (("exclusiveMinimum", ">"), ("minimum", "≥"), ("exclusiveMaximum", "<"),
             ("maximum", "≤"))
    bounds = [f"{sign} {prop[key]:g}" for key, sign in signs if key in prop]
    return f" ({', '.join(bounds)})" if bounds else ""


def _without_null(prop: dict) -> dict:
    """The property without its ``null`` alternative (TOML has no null)."""
    options = [p for p in prop.get("anyOf", ()) if p.get("type") != "null"]
    if "anyOf" not in prop or len(options) == len(prop["anyOf"]):
        return prop
    rest = {k: v for k, v in prop.items() if k != "anyOf"}
    return {**rest, **options[0]} if len(options) == 1 else {**rest, "anyOf": options}


def _ref(prop: dict) -> str:
    return prop["$ref"].rsplit("/", 1)[-1]


def _toml(value) -> str:
    """A default as it is written in TOML."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, list | tuple):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    return repr(value)


def _text(text: str) -> str:
    """Text on one line, reST's double-backtick code spans as Markdown ones."""
    return " ".join(text.split()).replace("``", "`")


def _cell(text: str) -> str:
    """Text for a table cell: pipes outside code spans escaped."""
    parts = _text(text).split("`")
    return "`".join(p if i % 2 else p.replace("|", "\\|") for i, p in enumerate(parts))


# --- command line -------------------------------------------------------------------------------
DEFAULT = re.compile(r"\s*\[(?:default: (?P<default>.*)|(?P<required>required))\]$")


def cli_reference() -> str:
    """Markdown of every command: its help, usage and options, as ``--help`` has them."""
    import click
    import typer

    from ergoloc.cli import app

    group = typer.main.get_command(app)
    root = click.Context(group, info_name="ergoloc")
    out = [_text(group.help or ""), "", "```text", group.get_usage(root), "```", "",
           "Global options (before the command):", "", _options(group, root)]
    for name in group.list_commands(root):
        command = group.get_command(root, name)
        ctx = click.Context(command, info_name=name, parent=root)
        out += [f"## `ergoloc {name}`", "", _text(command.help or ""), "", "```text",
                command.get_usage(ctx), "```", "", _options(command, ctx)]
    return "\n".join(out)


def _options(command, ctx) -> str:
    rows = ["| option | default | description |", "|---|---|---|"]
    for param in command.get_params(ctx):
        record = param.get_help_record(ctx)
        if record is None or param.name == "help":
            continue
        opts, help_text = record
        match = DEFAULT.search(help_text)
        default = ""
        if match:
            help_text = help_text[:match.start()]
            default = "required" if match["required"] else f"`{match['default']}`"
        rows.append(f"| `{opts}` | {default} | {_cell(help_text)} |")
    return "\n".join(rows) + "\n" if len(rows) > 2 else "No options.\n"
