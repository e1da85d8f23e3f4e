"""Benchmark: the whole simulated human-subject experiment in-process.

Times (1) one input period of the compiled pipeline (15 control ticks + the PSVF) against the
pure-Python kinematic reference, and (2) a full session (default 9 subjects × 80 trials) with
the process pool. Prints a Markdown table for docs/benchmarks/experiment.md.

    .venv/bin/python bench/experiment_session.py [--subjects 9] [--trials 80] [--plant wam] [--workers 2]
"""
from __future__ import annotations

import argparse
import os
import shutil
import tempfile
import time

import numpy as np

from psvf.experiment import config, protocol, runner
from psvf.experiment.session import read_rows
from psvf.sim import available_plants, make_pipeline


def per_period(cfg, plant, impl, n=400):
    pipe = make_pipeline(cfg, plant, impl)
    spec = protocol.make_trial(cfg, 1, 1, 0.5)
    rng = np.random.default_rng(0)
    us = rng.uniform(-0.3, 0.3, (n, 6))
    times = []
    i = 0
    while i < n:
        runner._begin(pipe, spec)
        while pipe.state == 0 and i < n:
            t0 = time.perf_counter()
            pipe.step(us[i])
            times.append(time.perf_counter() - t0)
            i += 1
    return np.median(times) * 1e6, pipe.ticks_per_input


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--subjects", type=int, default=9)
    ap.add_argument("--trials", type=int, default=80)
    ap.add_argument("--plant", default=None)
    ap.add_argument("--workers", type=int, default=None)
    a = ap.parse_args()
    cfg = config.load_config(overrides={"session.subjects": a.subjects, "session.trials_per_subject": a.trials})
    plant = a.plant or runner.default_plant()
    print(f"plants built: {available_plants()}, CPUs: {os.cpu_count()}")
    rows = []
    for pl, impl in (("kinematic", "python"), ("kinematic", "cpp"), ("wam", "cpp")):
        if impl == "cpp" and pl not in available_plants():
            continue
        us, ticks = per_period(cfg, pl, impl)
        rows.append((f"one input period ({ticks} control ticks + PSVF), {pl}, {impl}", f"{us:.1f} µs",
                     f"{us / ticks:.2f} µs/tick"))
    out = tempfile.mkdtemp(prefix="psvf-bench-")
    try:
        t0 = time.perf_counter()
        runner.run_session(cfg, os.path.join(out, "s"), plant, workers=a.workers, progress=True)
        wall = time.perf_counter() - t0
        tr = read_rows(os.path.join(out, "s", "trials.csv"))
    finally:
        shutil.rmtree(out, ignore_errors=True)
    sim_s = sum(r["duration"] for r in tr)
    rows.append((f"session {a.subjects} subjects × {a.trials} trials, {plant}, workers={a.workers or 'auto'}",
                 f"{wall:.1f} s wall", f"{len(tr)} trials, {sim_s:.0f} s simulated ({sim_s / wall:.0f}× real time)"))
    print("\n| work | time | note |\n|---|---|---|")
    for r in rows:
        print("| " + " | ".join(r) + " |")


if __name__ == "__main__":
    main()
