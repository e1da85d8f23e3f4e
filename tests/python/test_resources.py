"""Shipped configs and data are found in the source tree and in an installed package."""
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

import psvf._resources as res

ROOT = Path(__file__).resolve().parents[2]


def test_source_tree_files_are_found_in_place():
    assert res.shipped_file("configs/grasp/mug.toml") == ROOT / "configs/grasp/mug.toml"
    assert res.shipped_file("configs/experiment/default.toml") == ROOT / "configs/experiment/default.toml"


def test_missing_file_names_where_it_looked():
    with pytest.raises(FileNotFoundError, match="configs/nope.toml"):
        res.shipped_file("configs/nope.toml")


def test_installed_layout_finds_the_package_share_dir(tmp_path):
    # A package laid out as the wheel installs it: psvf/ with share/configs and share/data, no source tree.
    site = tmp_path / "site"
    pkg = site / "psvf"
    pkg.mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    shutil.copy(ROOT / "python/psvf/_resources.py", pkg / "_resources.py")
    (pkg / "share/configs/grasp").mkdir(parents=True)
    (pkg / "share/configs/grasp/mug.toml").write_text("# installed copy\n")
    code = textwrap.dedent("""
        import psvf._resources as r
        print(r.shipped_file("configs/grasp/mug.toml"))
    """)
    out = subprocess.run([sys.executable, "-S", "-c", code], cwd=tmp_path, env={"PYTHONPATH": str(site)},
                         capture_output=True, text=True, check=True).stdout.strip()
    assert Path(out) == pkg / "share/configs/grasp/mug.toml"
