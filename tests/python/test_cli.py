import subprocess
import sys
import tomllib
from pathlib import Path

import psvf

ROOT = Path(__file__).resolve().parents[2]


def test_version_matches_pyproject():
    meta = tomllib.loads((ROOT / "pyproject.toml").read_text())
    assert psvf.__version__ == meta["project"]["version"]


def test_cli_prints_version():
    out = subprocess.run([sys.executable, "-m", "psvf.cli", "--version"], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == psvf.__version__
