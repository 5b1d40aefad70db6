"""Version and entry points of the command line."""

import subprocess
import sys

from typer.testing import CliRunner

import ergoloc
from ergoloc.cli import app


def test_version_option_prints_the_package_version():
    result = CliRunner().invoke(app, ["--version"])
    assert result.exit_code == 0
    assert result.output.strip() == f"ergoloc {ergoloc.__version__}"


def test_python_dash_m_runs_the_cli():
    out = subprocess.run([sys.executable, "-m", "ergoloc", "--version"], capture_output=True,
                         text=True, check=True)
    assert out.stdout.strip() == f"ergoloc {ergoloc.__version__}"
    helped = subprocess.run([sys.executable, "-m", "ergoloc", "--help"], capture_output=True,
                            text=True, check=True)
    assert "benchmark" in helped.stdout and "generate" in helped.stdout
