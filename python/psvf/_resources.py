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


def _shipped_dirs(relative: str) -> list[Path]:
    """The shipped directories ``relative`` (e.g. ``configs/runtime``) that exist, source tree first."""
    return [d for d in [SOURCE_ROOT / relative] + [s / relative for s in _package_share_dirs()] if d.is_dir()]


def config_names(kind: str) -> list[str]:
    """Names of the shipped configs of ``kind`` (``"runtime"``, ``"experiment"``, ``"grasp"``,
    ``"scenes"``, ...): the stems of ``configs/<kind>/*.toml``, sorted."""
    names: set[str] = set()
    for d in _shipped_dirs(f"configs/{kind}"):
        names.update(p.stem for p in d.glob("*.toml") if p.is_file())
    return sorted(names)


def resolve_config(kind: str, name_or_path: str | Path, option: str = "--config") -> Path:
    """The config file meant by ``name_or_path``: a shipped name (``"sim"`` for
    ``configs/runtime/sim.toml``) or a path to a file. A value that looks like a path (it has a
    ``/`` or ends in ``.toml``) or names an existing file is a path; anything else a name.

    Raises :class:`psvf._schema.ConfigError` (a ValueError) naming ``option``, the value, the
    closest shipped name and the list of names when it is neither.
    """
    from ._schema import ConfigError, did_you_mean

    text = str(name_or_path)
    path = Path(text).expanduser()
    looks_like_path = isinstance(name_or_path, Path) or "/" in text or text.endswith(".toml")
    if path.is_file():
        return path
    names = config_names(kind)
    if not looks_like_path and text in names:
        return shipped_file(f"configs/{kind}/{text}.toml")
    shipped = ", ".join(names) or "none"
    if looks_like_path:
        what = "is a directory, not a TOML file" if path.is_dir() else "no such file"
        raise ConfigError(f"{text}: {what}; give a path to a TOML file or a shipped {kind} "
                          f"config name ({shipped})", key=option)
    raise ConfigError(f"{text!r} is neither a file nor a shipped {kind} config{did_you_mean(text, names)}; "
                      f"shipped: {shipped}", key=option)
