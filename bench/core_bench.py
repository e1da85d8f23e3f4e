#!/usr/bin/env python3
"""Python-level benchmark of the fixture core at n = 6, m ∈ {8, 64, 1000}.

Compares, per single command:
  psvf greedy / cone  (PositiveSpanFixture.filter, one call from Python)
  numpy greedy        (a pure-NumPy implementation of the same law, eqs. 2-11)
  scipy nnls          (scipy.optimize.nnls + the law, the exact cone projection)
and the batch path PositiveSpanFixture.filter_batch (commands/s, GIL released).

Run:  .venv/bin/python bench/core_bench.py [--quick] [--json out.json]
"""
from __future__ import annotations

import argparse
import json
import statistics
import time

import numpy as np
from scipy.optimize import nnls
from tqdm import tqdm

import psvf

N = 6
MS = (8, 64, 1000)


def numpy_greedy_filter(delta_star: np.ndarray, phi: np.ndarray, c_tau: float) -> np.ndarray:
    """The greedy law in plain NumPy (explicit deflation, eqs. 6-11, then eqs. 2-4)."""
    w = delta_star.copy()
    r = phi.copy()
    len0 = np.linalg.norm(delta_star, axis=0)
    active = len0 > 0
    picks = []
    tol = 1e-12 * np.linalg.norm(phi)
    for _ in range(phi.shape[0]):
        lengths = np.linalg.norm(w, axis=0)
        active &= lengths > 1e-9 * len0
        if not active.any():
            break
        proj = np.where(active, (r @ w) / np.where(active, lengths, 1.0), -np.inf)
        j = int(np.argmax(proj))
        if proj[j] <= tol:
            break
        u = w[:, j] / lengths[j]
        picks.append(j)
        active[j] = False
        r = r - (r @ u) * u
        w = w - np.outer(u, u @ w)
    phi_delta = phi - r
    return phi_delta + c_tau * (phi - phi_delta)


def scipy_cone_filter(delta_star: np.ndarray, phi: np.ndarray, c_tau: float) -> np.ndarray:
    lam, _ = nnls(delta_star, phi)
    phi_delta = delta_star @ lam
    return phi_delta + c_tau * (phi - phi_delta)


def problem(m: int, seed: int = 42):
    rng = np.random.default_rng(seed)
    d = rng.standard_normal((N, m))
    d[3:, 0::3] = 0.0   # translational-only columns
    d[:3, 1::3] = 0.0   # rotational-only columns
    phis = rng.standard_normal((4096, N))
    return np.asfortranarray(d), phis


def per_call_us(fn, phis, repeats: int, calls: int) -> float:
    """Median over `repeats` of the mean process CPU time per call (µs) of `calls` calls.

    CPU time rather than wall time: the machine is shared, and wall time includes the time
    other processes hold the cores.
    """
    samples = []
    for _ in range(repeats):
        t0 = time.process_time()
        for i in range(calls):
            fn(phis[i % len(phis)])
        samples.append((time.process_time() - t0) / calls * 1e6)
    return statistics.median(samples)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer repetitions (a smoke run)")
    ap.add_argument("--json", help="also write the results to this JSON file")
    args = ap.parse_args()
    repeats = 3 if args.quick else 7
    rows = []
    jobs = [(m, name) for m in MS for name in ("psvf greedy", "numpy greedy", "psvf cone", "scipy nnls")]
    for m, name in tqdm(jobs, desc="single calls", unit="case"):
        d, phis = problem(m)
        if name == "psvf greedy":
            f = psvf.PositiveSpanFixture(N, 0.2, "greedy", capacity=m)
            fn = lambda p: f.filter(p, d)  # noqa: E731
        elif name == "psvf cone":
            f = psvf.PositiveSpanFixture(N, 0.2, "cone", capacity=m)
            fn = lambda p: f.filter(p, d)  # noqa: E731
        elif name == "numpy greedy":
            fn = lambda p: numpy_greedy_filter(d, p, 0.2)  # noqa: E731
        else:
            fn = lambda p: scipy_cone_filter(d, p, 0.2)  # noqa: E731
        calls = max(20, int(2e5 / (m + 50))) if "psvf" in name else max(20, int(2e4 / (m + 50)))
        rows.append({"m": m, "impl": name, "us_per_call": per_call_us(fn, phis, repeats, calls)})

    batch = []
    for m in tqdm(MS, desc="filter_batch", unit="m"):
        d, _ = problem(m)
        rng = np.random.default_rng(1)
        count = 1_000_000 if m == 8 else (200_000 if m == 64 else 20_000)
        phis = rng.standard_normal((count, N))
        for method in ("greedy", "cone"):
            f = psvf.PositiveSpanFixture(N, 0.2, method, capacity=m)
            f.filter_batch(phis[:1000], d)  # warm up
            wall, cpu = [], []
            for _ in range(repeats if m == 8 else 3):
                t0, c0 = time.perf_counter(), time.process_time()
                f.filter_batch(phis, d)
                wall.append(time.perf_counter() - t0)
                cpu.append(time.process_time() - c0)
            batch.append({"m": m, "method": method,
                          "commands_per_s_cpu": count / statistics.median(cpu),
                          "commands_per_s_wall": count / statistics.median(wall)})

    print(f"\nsingle command from Python, n = {N} (median of {repeats} runs, CPU µs per call)")
    print(f"{'m':>6} {'psvf greedy':>12} {'numpy greedy':>13} {'ratio':>7} {'psvf cone':>10} {'scipy nnls':>11} {'ratio':>7}")
    for m in MS:
        r = {row["impl"]: row["us_per_call"] for row in rows if row["m"] == m}
        print(f"{m:>6} {r['psvf greedy']:>12.2f} {r['numpy greedy']:>13.2f} {r['numpy greedy'] / r['psvf greedy']:>6.0f}x"
              f" {r['psvf cone']:>10.2f} {r['scipy nnls']:>11.2f} {r['scipy nnls'] / r['psvf cone']:>6.0f}x")
    print(f"\nfilter_batch, n = {N} (commands per second, one thread; by CPU time and by wall time)")
    for b in batch:
        print(f"  m = {b['m']:>4}  {b['method']:<6}  {b['commands_per_s_cpu']:>12,.0f} /s CPU"
              f"  {b['commands_per_s_wall']:>12,.0f} /s wall")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"single": rows, "batch": batch}, fh, indent=2)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
