"""Where the runtime's installed pieces are: the control binaries, the generated Java types
(psvf_lcm.jar, for lcm-spy) and the system LCM jars.

Lookup order for binaries and the jar: the environment variable (``PSVF_BIN_DIR`` /
``PSVF_LCM_JAR``), then the installed copies (binaries in the ``bin/`` of the environment psvf is
installed in, where the wheel puts them; the jar in ``psvf/share`` of any ``sys.path`` entry),
then the build tree (``build/bin`` and ``build/lcmtypes`` of the source checkout, or of
``PSVF_BUILD``); the newest existing file wins among these, so a rebuilt tree is never shadowed by a
stale install. Binaries are last looked up on ``PATH``.
"""
from __future__ import annotations

import os
import shutil
import sys
import sysconfig
from pathlib import Path

BINARIES = ("psvf-hal", "psvf-wam-control", "psvf-fixture")
SYSTEM_JARS = ("/usr/share/java/lcm.jar", "/usr/share/java/jchart2d.jar")
DEFAULT_URL = "udpm://239.255.76.67:7667?ttl=0"

_REPO = Path(__file__).resolve().parents[3]


def _build_dir() -> Path:
    return Path(os.environ.get("PSVF_BUILD", _REPO / "build"))


def _package_dirs(sub: str) -> list[Path]:
    out = []
    for entry in sys.path:
        if entry:
            p = Path(entry) / "psvf" / sub
            if p.is_dir():
                out.append(p)
    return out


def _newest(paths: list[Path]) -> Path | None:
    existing = [p for p in paths if p.is_file()]
    if not existing:
        return None
    return max(existing, key=lambda p: p.stat().st_mtime)


def find_binary(name: str) -> Path:
    """Path of a psvf control binary (``psvf-hal``, ...); FileNotFoundError if absent."""
    env = os.environ.get("PSVF_BIN_DIR")
    if env:
        p = Path(env) / name
        if p.is_file():
            return p
        raise FileNotFoundError(f"{name}: not in PSVF_BIN_DIR={env}")
    found = _newest([d / name for d in _environment_bin_dirs()] + [_build_dir() / "bin" / name])
    if found:
        return found
    which = shutil.which(name)
    if which:
        return Path(which)
    raise FileNotFoundError(f"{name}: not installed: not in {', '.join(map(str, _environment_bin_dirs()))}, "
                            f"not in {_build_dir()}/bin and not on PATH (pip install psvf, or run scripts/bootstrap)")


def _environment_bin_dirs() -> list[Path]:
    """The scripts directory of the running environment (and of the interpreter's own prefix)."""
    dirs = [Path(sysconfig.get_path("scripts")), Path(sys.executable).parent]
    return list(dict.fromkeys(d for d in dirs if d.is_dir()))


def _is_native(path: Path) -> bool:
    try:
        with open(path, "rb") as f:
            return f.read(4) == b"\x7fELF"
    except OSError:
        return False


def find_lcm_tool(name: str) -> Path:
    """Path of the native LCM tool ``name`` (``lcm-logger``, ``lcm-logplayer``, ...).

    The PyPI ``lcm`` package installs ``lcm-logger`` etc. as Python wrappers that run the real
    executable as a *child*: a signal (or PR_SET_PDEATHSIG) reaches only the wrapper, and the
    real logger is left running as an orphan. So the first native executable on PATH is used,
    then the one that wrapper would run (``lcm/../bin`` of the Python package).
    """
    for d in os.environ.get("PATH", "").split(os.pathsep):
        p = Path(d or ".") / name
        if p.is_file() and os.access(p, os.X_OK) and _is_native(p):
            return p
    try:
        import lcm

        p = Path(lcm.__file__).resolve().parent.parent / "bin" / name
        if p.is_file() and _is_native(p):
            return p
    except ImportError:
        pass
    raise FileNotFoundError(f"{name}: no native executable on PATH nor in the lcm Python package "
                            "(Debian: apt-get install liblcm-bin)")


def find_lcm_jar() -> Path:
    """Path of psvf_lcm.jar, the generated Java message types."""
    env = os.environ.get("PSVF_LCM_JAR")
    if env:
        if Path(env).is_file():
            return Path(env)
        raise FileNotFoundError(f"PSVF_LCM_JAR={env} does not exist")
    found = _newest([d / "psvf_lcm.jar" for d in _package_dirs("share")] +
                    [_build_dir() / "lcmtypes" / "psvf_lcm.jar"])
    if found:
        return found
    raise FileNotFoundError("psvf_lcm.jar: not installed in the psvf package nor in the build tree "
                            "(run scripts/bootstrap)")


#: The jars of LCM's Java tools in the PyPI ``lcm`` package (``site-packages/share/java``).
_PYPI_JARS = ("lcm.jar", "jchart2d-3.2.2.jar", "xmlgraphics-commons-1.3.1.jar", "jide-oss-2.9.7.jar")


def lcm_java_jars() -> list[str]:
    """LCM's own jars for lcm-spy: Debian's (liblcm-java) when installed, else the copies the PyPI
    ``lcm`` package ships; FileNotFoundError naming both places when neither is there."""
    if all(Path(j).is_file() for j in SYSTEM_JARS):
        return list(SYSTEM_JARS)
    try:
        import lcm

        share = Path(lcm.__file__).resolve().parent.parent / "share" / "java"
    except ImportError:
        share = None
    if share is not None and all((share / j).is_file() for j in _PYPI_JARS):
        return [str(share / j) for j in _PYPI_JARS]
    raise FileNotFoundError(f"lcm.jar: neither {', '.join(SYSTEM_JARS)} (Debian: apt-get install liblcm-java "
                            f"libjchart2d-java) nor the PyPI lcm package's share/java ({share})")


def spy_classpath() -> str:
    """Class path for lcm-spy: the LCM jars plus the project's types."""
    return os.pathsep.join([*lcm_java_jars(), str(find_lcm_jar())])
