"""Physics grasp checks per second (MuJoCo, psvf.physics) on 1 and 2 worker processes.

    .venv/bin/python bench/physics_check.py [--poses 64] [--full]

Checks a fixed sample of the shipped grasp set (every k-th pose) on 1 and on 2 workers and
prints wall-clock and CPU rates (CPU: this process for 1 worker; for 2, the CPU time of each check
in its worker, from a second pass over the same poses). ``--full``
also times labelling the whole shipped set (509 poses) on 2 workers. The labels of the 1- and
2-worker runs are compared (they must be equal).
"""
from __future__ import annotations

import argparse
import os
import time

import numpy as np


_CHECKER = None


def _init() -> None:
    global _CHECKER
    from psvf.physics import GraspChecker
    _CHECKER = GraspChecker("mug")


def _timed(item):
    """One check in a worker, with the CPU time it took there."""
    c = time.process_time()
    r = _CHECKER.check(*item)
    return r, time.process_time() - c


def _worker_cpu(p, q) -> float:
    """CPU seconds the checks take on 2 worker processes (summed over the workers)."""
    import multiprocessing as mp
    with mp.get_context("forkserver").Pool(2, initializer=_init) as pool:
        return sum(t for _, t in pool.imap(_timed, list(zip(p, q)), chunksize=4))


def main() -> int:
    from psvf.grasp.sim import GraspPoses
    from psvf.physics import label_poses

    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--poses", type=int, default=64, help="poses in the sample (default: %(default)s)")
    ap.add_argument("--full", action="store_true", help="also label the whole shipped set on 2 workers")
    args = ap.parse_args()
    g = GraspPoses.load()
    idx = np.linspace(0, len(g) - 1, args.poses).astype(int)
    p, q = g.positions[idx], g.quats[idx]
    print(f"load average {os.getloadavg()[0]:.1f}; {len(idx)} poses of the shipped set")
    t, c = time.perf_counter(), time.process_time()
    one = label_poses(p, q, "mug", workers=1)
    wall1, cpu1 = time.perf_counter() - t, time.process_time() - c
    t = time.perf_counter()
    two = label_poses(p, q, "mug", workers=2)
    wall2 = time.perf_counter() - t
    cpu2 = _worker_cpu(p, q)
    n = len(idx)
    outcomes = {k: sum(r.outcome == k for r in one) for k in ("held", "drop", "collision")}
    print(f"outcomes {outcomes}; 1 and 2 workers agree: {one == two}")
    print(f"1 worker : {n / wall1:6.1f} checks/s wall, {n / cpu1:6.1f} checks/CPU-s")
    print(f"2 workers: {n / wall2:6.1f} checks/s wall, {n / cpu2:6.1f} checks/CPU-s per worker "
          f"(2 idle cores: {2 * n / cpu2:.1f} checks/s)")
    print(f"wall speed-up 2 vs 1 workers: {wall1 / wall2:.2f}")
    if args.full:
        t = time.perf_counter()
        label_poses(g.positions, g.quats, "mug", workers=2)
        wall = time.perf_counter() - t
        cpu = _worker_cpu(g.positions, g.quats)
        print(f"shipped set, {len(g)} poses, 2 workers: {wall:.1f} s wall ({len(g) / wall:.1f} checks/s), "
              f"{cpu:.1f} CPU-s ({len(g) / cpu:.1f} checks/CPU-s; {cpu / 2:.1f} s on 2 idle cores)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
