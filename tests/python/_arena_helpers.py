"""Small arena sweeps shared by the arena tests."""
from __future__ import annotations

from psvf.arena.config import load_config


def small_config(**sweep) -> dict:
    """A sweep of a few seconds: one two-object scene, two laws, the kinematic palm."""
    base = {"scenes": ["two_close"], "laws": ["none", "psvf"], "users": ["gamepad"], "subjects": 2, "trials": 2,
            "plant": "palm", "batch": 2}
    base.update(sweep)
    return load_config(sweep=base)
