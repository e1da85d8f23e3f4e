"""Arena throughput: trials/s of one sweep on the local process pool and on a local Ray
instance with the same number of CPUs, alternated, at the default batch size (docs/benchmarks/arena.md).

    nice -n 10 .venv/bin/python bench/arena_bench.py [--repeat 3] [--plant palm] [--workers 2]
"""
from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--plant", choices=["wam", "palm"], default=None, help="default: the config's")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--subjects", type=int, default=3)
    ap.add_argument("--trials", type=int, default=2)
    ap.add_argument("--batch", type=int, default=None, help="default: the config's")
    a = ap.parse_args(argv)

    import ray
    from psvf.arena.config import load_config
    from psvf.arena.executors import LocalExecutor, RayExecutor
    from psvf.arena.sweep import make_specs, run_sweep

    sweep = {"scenes": ["two_close"], "subjects": a.subjects, "trials": a.trials, "plant": a.plant, "batch": a.batch}
    cfg = load_config(sweep=sweep)
    n = len(make_specs(cfg))
    t0 = time.perf_counter()
    ray.init(num_cpus=a.workers, include_dashboard=False, log_to_driver=False, configure_logging=False)
    print(f"ray.init: {time.perf_counter() - t0:.1f} s")
    rex, lex = RayExecutor(), LocalExecutor(a.workers)
    rates = {"local": [], "ray": []}
    tmp = Path(tempfile.mkdtemp(prefix="arena-bench-"))
    csv = {}
    for r in range(a.repeat + 1):            # the first round warms Ray's workers up and is not counted
        for name, ex in (("local", lex), ("ray", rex)):
            out = tmp / f"{name}{r}"
            t = time.perf_counter()
            run_sweep(cfg, out, ex, progress=False)
            dt = time.perf_counter() - t
            csv.setdefault(name, (out / "trials.csv").read_bytes())
            if r > 0:
                rates[name].append(n / dt)
            print(f"round {r} {name:5s}: {n} trials in {dt:.2f} s = {n / dt:.1f} trials/s" + (" (warm-up)" if r == 0 else ""))
    ray.shutdown()
    same = csv["local"] == csv["ray"]
    lm, rm = statistics.median(rates["local"]), statistics.median(rates["ray"])
    ratios = [lo / ry for lo, ry in zip(rates["local"], rates["ray"])]
    print(f"plant {cfg['sweep']['plant']}, batch {cfg['sweep']['batch']}, {a.workers} workers, {n} trials per sweep, "
          f"load {os.getloadavg()[0]:.1f}")
    print(f"local pool: median {lm:.1f} trials/s; ray: median {rm:.1f} trials/s; "
          f"ray overhead (local/ray − 1) per round: {', '.join(f'{(x - 1) * 100:+.0f} %' for x in ratios)}; "
          f"median {(statistics.median(ratios) - 1) * 100:+.0f} %")
    print(f"rows byte-identical on both executors: {same}")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
