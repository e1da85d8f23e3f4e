"""Benchmark of the grasp-manifold sweep (DESIGN.md target: c_τ 0…1 × 10 seeds × 10 000 steps ≤ 10 s).

Times the whole sweep (11 c_τ × 10 seeds × greedy and cone, as ``psvf grasp-sim`` runs it) on
all cores and on one thread, and the C++ loop against the Python reference loop per step.
Run: ``.venv/bin/python bench/grasp_sweep.py [--repeat 3]``.
"""
from __future__ import annotations

import argparse
import os
import statistics
import time

import numpy as np

from psvf.grasp.config import load_config
from psvf.grasp.sim import GraspPoses, commands, reference_run, run_one, run_sweep


def timed(fn, repeat):
    out = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t)
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    cfg = load_config()
    poses = GraspPoses.load()
    print(f"grasp set: {len(poses)} poses; cores: {os.cpu_count()}; load average: {os.getloadavg()}")
    rows = run_sweep(poses, cfg)
    steps = sum((r["steps"] if r["steps"] is not None else cfg.sim.steps) for r in rows)
    print(f"sweep: {len(rows)} runs, {steps} simulated steps in total")
    for threads in (0, 1):
        t = timed(lambda: run_sweep(poses, cfg, threads=threads), args.repeat)
        print(f"whole sweep, threads={threads or os.cpu_count()}: median {statistics.median(t):.3f} s "
              f"(min {min(t):.3f}, max {max(t):.3f}) over {args.repeat}; "
              f"{statistics.median(t) / steps * 1e6:.2f} µs per step")
    cmds = commands(0, 10000, cfg.sim.command_bound)
    t_cpp = timed(lambda: run_one(poses, 1.0, cfg=cfg, cmds=cmds, record=False), args.repeat)
    per_cpp = statistics.median(t_cpp) / 10000
    n_ref = 300
    t_ref = timed(lambda: reference_run(poses, 1.0, cmds[:n_ref], cfg), 1)
    per_ref = t_ref[0] / n_ref
    print(f"one run of 10000 steps (c_tau=1, greedy), C++: {statistics.median(t_cpp) * 1e3:.1f} ms "
          f"({per_cpp * 1e6:.2f} µs/step); Python reference: {per_ref * 1e6:.0f} µs/step; "
          f"ratio {per_ref / per_cpp:.0f}x")


if __name__ == "__main__":
    main()
