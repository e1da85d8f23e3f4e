"""psvf — Positive-Span Virtual Fixtures for shared control of robot arms.

The fixture laws and generators are importable from the top level; the larger
subpackages (``robots``, ``sim``, ``scoring``, ``experiment``, ``grasp``,
``runtime``) are imported on first use.
"""
from __future__ import annotations

import importlib

from ._version import __version__

_SUBMODULES = {
    "core", "fixtures", "rotations", "robots", "sim", "scoring", "stats",
    "experiment", "subjects", "grasp", "runtime", "figures", "cli",
    "scenes", "intent", "assist",
}

#: The names that come from the compiled core (psvf._core, through psvf.core).
_CORE_NAMES = {"LinearFixture", "PositiveSpanFixture", "filter_command", "ortho_impedance", "pos_vectors",
               "project", "fixtures"}
_core_import_error: ImportError | None = None

try:  # the fixture laws; absent only while the compiled core is being built
    from .core import (  # noqa: F401
        LinearFixture,
        PositiveSpanFixture,
        filter_command,
        ortho_impedance,
        pos_vectors,
        project,
    )
    from . import fixtures  # noqa: F401
except ImportError as _err:  # pragma: no cover - reported on first use instead
    _core_import_error = _err


__all__ = [
    "__version__", "LinearFixture", "PositiveSpanFixture", "filter_command", "ortho_impedance",
    "pos_vectors", "project", "fixtures",
]


def __getattr__(name: str):
    if name in _CORE_NAMES and _core_import_error is not None:
        # the compiled module failed to load: say why, not "no attribute"
        raise ImportError(f"psvf.{name} is unavailable because the compiled module psvf._core failed to "
                          f"load: {_core_import_error}") from _core_import_error
    if name in _SUBMODULES:
        return importlib.import_module(f"{__name__}.{name}")
    raise AttributeError(f"module 'psvf' has no attribute {name!r}")
