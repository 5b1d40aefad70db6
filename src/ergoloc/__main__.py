"""``python -m ergoloc``: the command-line interface."""

from ergoloc.cli import app

# Guarded: worker processes started with "spawn" import the main module again.
if __name__ == "__main__":
    app(prog_name="ergoloc")
