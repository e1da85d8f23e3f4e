"""Benchmark of the distributed 500 Hz control loop over LCM on loopback.

Runs psvf-hal (sim WAM, sim gamepad), psvf-wam-control and psvf-fixture for --seconds, the two
loop processes with --realtime (SCHED_FIFO where permitted), and reports from their own
timing records (written with --stats-file at exit):

* control period jitter: |interval between HAL ticks − 2 ms| (the loop clock), and the same for
  the joint states arriving at psvf-wam-control;
* input → joint-command latency: joint state published by psvf-hal → the joint command that
  answers it received back by psvf-hal (two LCM hops and the controller's tick), and inside
  psvf-wam-control from state received to command published;
* twist → joint command: fixture's twist published → first joint command using it (this waits
  for the next 2 ms tick by design, so it is bounded by the period, not by the bus);
* messages dropped: states without an answer in their period, decoder/validation drops.

    .venv/bin/python bench/runtime_loop.py --seconds 60 [--json out.json]
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

from tqdm import tqdm

from psvf.runtime import paths, ports


def run(seconds: float, realtime: bool, url: str | None = None, progress: bool = True) -> dict:
    url = url or ports.private_url()
    tmp = tempfile.mkdtemp(prefix="psvf_bench_")
    hal_json, wam_json = os.path.join(tmp, "hal.json"), os.path.join(tmp, "wam.json")
    rt = ["--realtime"] if realtime else []
    procs = [
        subprocess.Popen([str(paths.find_binary("psvf-wam-control")), "--lcm-url", url, "--stats-file", wam_json,
                          "--duration", str(seconds + 1.0), *rt]),
        subprocess.Popen([str(paths.find_binary("psvf-fixture")), "--lcm-url", url, "--duration", str(seconds + 1.0),
                          "--c-tau", "0.5"]),
    ]
    time.sleep(0.5)
    procs.append(subprocess.Popen([str(paths.find_binary("psvf-hal")), "--lcm-url", url, "--stats-file", hal_json,
                                   "--duration", str(seconds), "--positioner", "sim", "--input", "sim",
                                   "--input-script", _script(tmp), "--input-loop", *rt]))
    for _ in tqdm(range(int(seconds)), desc="500 Hz loop over LCM", unit="s", disable=not progress):
        time.sleep(1.0)
    for p in procs:
        p.wait(timeout=30)
    with open(hal_json) as f:
        hal = json.load(f)
    with open(wam_json) as f:
        wam = json.load(f)
    return {"seconds": seconds, "realtime": realtime, "hal": hal, "wam_control": wam}


def _script(tmp: str) -> str:
    # A gamepad that keeps moving back and forth so the arm keeps tracking: 2 s one way, 2 s
    # back (the script loops after the last keyframe's 1 s hold).
    path = os.path.join(tmp, "input.csv")
    with open(path, "w") as f:
        f.write("0.0, 0.8, 0, 0, 0, 0, 0\n2.0, -0.8, 0, 0, 0, 0, 0\n3.0, -0.8, 0, 0, 0, 0, 0\n")
    return path


def summary(r: dict) -> str:
    hal, wam = r["hal"], r["wam_control"]
    ticks = hal["period_us"]["count"] + 1
    answered = hal["latency_us"]["count"]
    drops_hal = {k: v for k, v in hal["counters"].items() if k.startswith("drop.")}
    drops_wam = {k: v for k, v in wam["counters"].items() if k.startswith("drop.")}
    late = hal["counters"].get("arm.late_command", 0)
    held = hal["counters"].get("arm.hold_watchdog", 0)
    lines = [
        f"{r['seconds']:.0f} s, realtime={r['realtime']}, {ticks} HAL ticks",
        f"control period jitter (HAL clock)        p50 {hal['jitter_us']['p50']:.1f} us   p99 {hal['jitter_us']['p99']:.1f} us   max {hal['jitter_us']['max']:.0f} us",
        f"state arrival jitter (wam-control)       p50 {wam['jitter_us']['p50']:.1f} us   p99 {wam['jitter_us']['p99']:.1f} us   max {wam['jitter_us']['max']:.0f} us",
        f"state -> command round trip (HAL)        p50 {hal['latency_us']['p50']:.1f} us   p99 {hal['latency_us']['p99']:.1f} us   max {hal['latency_us']['max']:.0f} us",
        f"state in -> command out (wam-control)    p50 {wam['latency_us']['p50']:.1f} us   p99 {wam['latency_us']['p99']:.1f} us   max {wam['latency_us']['max']:.0f} us",
        f"twist -> first joint command             p50 {wam['twist_latency_us']['p50']:.0f} us   p99 {wam['twist_latency_us']['p99']:.0f} us",
        f"states not answered within their period: {ticks - answered} of {ticks} (late commands reused {late}, device holds {held})",
        f"decode/validation drops: hal {sum(drops_hal.values())}, wam-control {sum(drops_wam.values())}",
    ]
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--no-realtime", action="store_true", help="do not ask for SCHED_FIFO")
    ap.add_argument("--json", default=None, help="write the raw statistics here")
    args = ap.parse_args(argv)
    r = run(args.seconds, not args.no_realtime)
    print(summary(r))
    if args.json:
        with open(args.json, "w") as f:
            json.dump(r, f, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
