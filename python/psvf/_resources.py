"""Where the files shipped with psvf (``configs/``, ``data/``) are found.

In the editable development install they are used in place in the source tree (so an edited
config takes effect at once); in an installed package they are under ``psvf/share/``, where the
build installs them.
"""
from __future__ import annotations

import importlib.util
from pathlib import Path

#: The source tree root, when the package is used in place (python/psvf/_resources.py).
SOURCE_ROOT = Path(__file__).resolve().parents[2]


def _package_share_dirs() -> list[Path]:
    spec = importlib.util.find_spec("psvf")
    dirs = []
    for location in (spec.submodule_search_locations or []) if spec else []:
        dirs.append(Path(location) / "share")
    return dirs


def shipped_file(relative: str) -> Path:
    """Path of a shipped file, e.g. ``shipped_file("configs/grasp/mug.toml")``.

    Looks in the source tree first, then in the installed package's ``share/``. Raises
    FileNotFoundError naming every place it looked when the file is in none of them.
    """
    candidates = [SOURCE_ROOT / relative] + [d / relative for d in _package_share_dirs()]
    for path in candidates:
        if path.is_file():
            return path
    raise FileNotFoundError(f"{relative}: not found in {', '.join(str(c.parent) for c in candidates)}")
