"""The files a project is expected to have, and the version written in one place only."""
import re
import tomllib
from importlib.metadata import metadata, version
from pathlib import Path

import psvf
from psvf import _version

ROOT = Path(__file__).resolve().parents[2]
VERSION_RE = re.compile(r"\b\d+\.\d+\.\d+\b")


def test_version_is_written_once_and_read_everywhere():
    assert psvf.__version__ == _version.__version__ == version("psvf")
    meta = tomllib.loads((ROOT / "pyproject.toml").read_text())
    assert "version" not in meta["project"] and "version" in meta["project"]["dynamic"]
    provider = meta["tool"]["scikit-build"]["metadata"]["version"]
    assert provider["input"] == "python/psvf/_version.py"
    # CMake reads it from the same file: no version number in the project() call.
    cmake = (ROOT / "CMakeLists.txt").read_text()
    project_call = re.search(r"^project\(psvf[^)]*\)", cmake, re.M).group(0)
    assert not VERSION_RE.search(project_call), project_call
    assert "python/psvf/_version.py" in cmake


def test_citation_and_changelog_name_this_version():
    cff = (ROOT / "CITATION.cff").read_text()
    assert re.search(rf'^version: "{re.escape(psvf.__version__)}"$', cff, re.M)
    assert "preferred-citation:" in cff and "Generalized Virtual Fixtures" in cff and "year: 2013" in cff
    changelog = (ROOT / "CHANGELOG.md").read_text()
    assert "Keep a Changelog" in changelog
    assert f"## [{psvf.__version__}]" in changelog


def test_licence_is_bsd_3_clause_in_the_tree_and_the_metadata():
    text = (ROOT / "LICENSE").read_text()
    assert text.startswith("BSD 3-Clause License")
    meta = metadata("psvf")
    assert meta["License"] == "BSD-3-Clause"
    assert "License :: OSI Approved :: BSD License" in meta.get_all("Classifier")
