"""How the Table I shape depends on the simulation's free choices (step size, tolerances, rot_scale).

For each variant of configs/grasp/mug.toml's [sim] values: median steps at c_τ = 0, the ratio
steps(0.5)/steps(0) and the highest c_τ whose median run converged (greedy, 10 seeds).
Run: ``.venv/bin/python bench/grasp_sensitivity.py``.
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from psvf.grasp.config import load_config
from psvf.grasp.report import highest_converged, summarize
from psvf.grasp.sim import GraspPoses, run_sweep

VARIANTS = [
    {},
    {"step_size": 0.00025},
    {"step_size": 0.001},
    {"position_tolerance": 0.005, "orientation_tolerance": 0.05},
    {"position_tolerance": 0.02, "orientation_tolerance": 0.2},
    {"rot_scale": 0.05},
    {"rot_scale": 0.2},
]


def main() -> None:
    base = load_config()
    poses = GraspPoses.load()
    print("| variant | median steps c_τ=0 | ratio 0.3 | ratio 0.5 | highest c_τ with converged median |")
    print("|---|---|---|---|---|")
    for v in VARIANTS:
        cfg = replace(base, sim=replace(base.sim, **v))
        s = summarize(run_sweep(poses, cfg, methods=("greedy",)))
        by = {r["c_tau"]: r for r in s}
        name = ", ".join(f"{k}={val}" for k, val in v.items()) or "shipped config"
        r3 = by[0.3]["ratio"]
        r5 = by[0.5]["ratio"]
        fmt = lambda x: f"{x:.2f}" if np.isfinite(x) else "n/c"  # noqa: E731
        print(f"| {name} | {by[0.0]['median']:.0f} | {fmt(r3)} | {fmt(r5)} | {highest_converged(s, 'greedy')} |")


if __name__ == "__main__":
    main()
