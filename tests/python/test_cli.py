import subprocess
import sys
import tomllib
from pathlib import Path

import psvf

ROOT = Path(__file__).resolve().parents[2]


def test_version_matches_the_installed_metadata():
    from importlib.metadata import version

    assert psvf.__version__ == version("psvf")


def test_cli_prints_version():
    out = subprocess.run([sys.executable, "-m", "psvf.cli", "--version"], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == psvf.__version__
