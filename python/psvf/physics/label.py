"""Labelling many palm poses with the physics check, on one or several worker processes.

The outcome of a pose depends only on the pose and the config (the check has no random element and
each worker builds its own model), so the labels are the same for any number of workers.
"""
from __future__ import annotations

import csv
import multiprocessing as mp
from pathlib import Path

import numpy as np

from .check import CheckResult, GraspChecker
from .config import PhysicsConfig, load_config

#: CSV columns of :func:`write_labels_csv`.
CSV_COLUMNS = ("index", "x", "y", "z", "qx", "qy", "qz", "qw", "outcome", "phase", "close_time", "contacts",
               "max_shift", "max_angle_deg", "penetration")

_WORKER: GraspChecker | None = None


def _init(obj: str, cfg: PhysicsConfig) -> None:
    global _WORKER
    _WORKER = GraspChecker(obj, cfg)


def _run(item) -> CheckResult:
    p, q = item
    return _WORKER.check(p, q)


def label_poses(positions, quats, object: str = "mug", cfg: PhysicsConfig | None = None,  # noqa: A002
                workers: int = 1, progress: bool = False) -> list[CheckResult]:
    """Checks every palm pose (positions (N, 3) m, quats (N, 4) xyzw, object frame) against ``object``.

    ``workers``: processes (1: in this process). ``progress``: a tqdm bar on stderr. Returns the
    results in pose order.
    """
    p = np.atleast_2d(np.asarray(positions, float))
    q = np.atleast_2d(np.asarray(quats, float))
    if p.ndim != 2 or p.shape[1] != 3 or q.shape != (len(p), 4):
        raise ValueError(f"positions/quats: expected (N, 3) and (N, 4), got {np.shape(positions)} and {np.shape(quats)}")
    if not isinstance(workers, int) or isinstance(workers, bool) or workers < 1:
        raise ValueError(f"workers: expected a positive integer, got {workers!r}")
    cfg = cfg or load_config()
    items = list(zip(p, q))
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=len(items), desc=f"grasp check ({object})", unit="pose")
    out: list[CheckResult] = []
    try:
        if workers == 1:
            checker = GraspChecker(object, cfg)
            for pi, qi in items:
                out.append(checker.check(pi, qi))
                if bar:
                    bar.update(1)
        else:
            ctx = mp.get_context("forkserver")
            with ctx.Pool(workers, initializer=_init, initargs=(object, cfg)) as pool:
                for r in pool.imap(_run, items, chunksize=4):
                    out.append(r)
                    if bar:
                        bar.update(1)
    finally:
        if bar:
            bar.close()
    return out


def write_labels_csv(path: str | Path, positions, quats, results: list[CheckResult]) -> None:
    """One row per pose: index, pose, outcome and the check's numbers (:class:`CheckResult`)."""
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(CSV_COLUMNS)
        for i, (p, q, r) in enumerate(zip(positions, quats, results)):
            w.writerow([i, *(f"{v:.6f}" for v in p), *(f"{v:.6f}" for v in q), r.outcome, r.phase,
                        f"{r.close_time:.3f}", r.contacts, f"{r.max_shift:.5f}", f"{r.max_angle_deg:.3f}",
                        f"{r.penetration:.5f}"])


def read_labels_csv(path: str | Path) -> list[dict]:
    """Rows of a labels CSV as dicts (strings)."""
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))
