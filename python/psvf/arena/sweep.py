"""A sweep: every (scene, user, subject, trial, seed, law) of the arguments, run by an executor
into an arena session, with a progress bar over the whole sweep.

Trials are grouped into batches of ``batch`` specs (the executor's unit of work). A batch holds
the trials of consecutive keys; the rows it returns are committed one by one by this process as
the batch comes back, so an interruption loses at most the batches in flight, which a resumed
run does again (the same specs give the same rows).
"""
from __future__ import annotations

import copy
import sys
import time
from typing import Mapping

from psvf.arena.session import KIND, ArenaSession
from psvf.arena.trial import TrialSpec, run_batch

__all__ = ["make_specs", "run_sweep", "RESUME_LABELS"]

RESUME_LABELS = {f"config.sweep.{k}": f"--{k}" for k in ("scenes", "laws", "users", "subjects", "trials", "seeds",
                                                         "plant", "seed")}


def make_specs(cfg: Mapping) -> list[TrialSpec]:
    """The specs of the sweep in key order; the first trial of subject 1, seed 0 of every
    (scene, user, law) records its samples (the report's example trials)."""
    sw = cfg["sweep"]
    specs = []
    for scene in sw["scenes"]:
        for user in sw["users"]:
            for subject in range(1, int(sw["subjects"]) + 1):
                for trial in range(1, int(sw["trials"]) + 1):
                    for k in range(int(sw["seeds"])):
                        seed = int(sw["seed"]) + k
                        for law in sw["laws"]:
                            rec = subject == 1 and trial == 1 and k == 0
                            specs.append(TrialSpec(scene, user, subject, trial, seed, law, int(sw["subjects"]),
                                                   cfg, rec))
    return specs


def _batches(specs, size: int) -> list[list[TrialSpec]]:
    return [specs[i:i + size] for i in range(0, len(specs), size)]


def run_sweep(cfg: Mapping, out, executor, resume: bool = False, progress: bool = True,
              interrupt_after: int | None = None, task=run_batch) -> ArenaSession:
    """Runs (or resumes) the sweep of ``cfg`` into the session ``out`` with ``executor``.

    \\param interrupt_after  raise KeyboardInterrupt after committing that many trials (tests)
    \\param task             the function mapped over the batches (``run_batch``; tests wrap it)
    """
    from tqdm import tqdm

    sess = ArenaSession(out)
    specs = make_specs(cfg)
    run = {"config": copy.deepcopy(dict(cfg))}
    if resume:
        m, _ = sess.resume(run, RESUME_LABELS, say=sys.stderr)
        if sess.complete(m):
            return sess
    else:
        sess.create(run, len(specs))
    try:
        done = {KIND.key_of(r) for r in sess.rows()}
        todo = [s for s in specs if s.key not in done]
        t0 = time.perf_counter()
        bar = tqdm(total=len(specs), initial=len(specs) - len(todo), desc="arena", unit="trial",
                   disable=not progress, smoothing=0.05)
        committed, last_sync = 0, time.monotonic()
        try:
            for _, results in executor.map_unordered(task, _batches(todo, int(cfg["sweep"]["batch"]))):
                for row, samples in results:
                    sess.commit(row, samples)
                    committed += 1
                    bar.update(1)
                    if interrupt_after is not None and committed >= interrupt_after:
                        raise KeyboardInterrupt(f"injected interruption after {committed} trials")
                if time.monotonic() - last_sync > 10.0:
                    sess.sync()
                    last_sync = time.monotonic()
        finally:
            bar.close()
        wall = time.perf_counter() - t0
        rows = sess.sync()
        m = sess.manifest()
        m["runs"][-1].update({"executor": executor.describe(), "wall_s": round(wall, 3), "trials_run": committed})
        sess.write_manifest(m)
        sess.mark("complete" if len(rows) == len(specs) else "incomplete")
    except KeyboardInterrupt:
        if sess.exists() and sess.manifest().get("status") == "running":
            sess.sync()
            sess.mark("interrupted")
        raise
    return sess
