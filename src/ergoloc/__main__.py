"""``python -m ergoloc``: the command-line interface."""

from ergoloc.cli import app

app(prog_name="ergoloc")
