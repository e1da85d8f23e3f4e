#!/usr/bin/env python3
"""Cost of one WAM control tick driven from Python (controller.update + 2 ArmSim steps at 1 kHz).

Run: python bench/robot_python_tick.py [--ticks N]
"""
from __future__ import annotations

import argparse
import time

import numpy as np
from tqdm import tqdm

from psvf import robots


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--ticks", type=int, default=50_000)
    args = ap.parse_args()
    wam = robots.load("wam")
    sim = robots.ArmSim(wam, dt=0.001)
    ctl = robots.CartesianVelocityController(wam, dt=0.002)
    twist = np.array([0.02, -0.015, 0.01, 0.05, -0.05, 0.08])
    per_tick = []
    for _ in tqdm(range(5), desc="repetitions"):
        sim.set_state(robots.WAM_READY)
        ctl.reset(robots.WAM_READY)
        t0 = time.perf_counter()
        for k in range(args.ticks):
            if k % 1000 == 999:  # stay in the workspace
                sim.set_state(robots.WAM_READY)
                ctl.reset(robots.WAM_READY)
            tau = ctl.update(twist, sim.q, sim.qd)
            sim.step(tau, 2)
        per_tick.append((time.perf_counter() - t0) / args.ticks)
    print(f"python tick (update + 2 sim steps): median {1e6 * np.median(per_tick):.1f} us, "
          f"min {1e6 * min(per_tick):.1f} us over 5 x {args.ticks} ticks")


if __name__ == "__main__":
    main()
