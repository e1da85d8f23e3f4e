"""Shared helpers of the experiment tests (not a test module)."""
from psvf.sim import available_plants


def fast_impl() -> tuple[str, str]:
    """(plant, impl) of the fastest in-process pipeline this build offers: the compiled
    kinematic palm when psvf_sim is built, else the Python reference."""
    return ("kinematic", "cpp") if "kinematic" in available_plants() else ("kinematic", "python")
