"""Benchmark of ``psvf view`` beside the running system: the 500 Hz loop of bench/runtime_loop.py
(psvf-hal, psvf-wam-control, psvf-fixture over LCM on loopback) is run in alternating rounds without
and with a ``psvf view`` process watching the same bus and one headless Chromium page connected to it.

Reported per condition: the loop's control-period jitter p99 (HAL clock) and state -> command round
trip p99; with the view: the updates per second the browser receives (websocket frames carrying scene
updates, counted in the page) and the view process's CPU use (utime + stime from /proc).

    .venv/bin/python bench/view.py --seconds 20 --rounds 2 [--json out.json]
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import threading
import time

import numpy as np
from tqdm import tqdm

sys.path.insert(0, os.path.dirname(__file__))
import runtime_loop  # noqa: E402

from psvf.view import browser as B  # noqa: E402


def _cpu_seconds(pid: int) -> float:
    with open(f"/proc/{pid}/stat") as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def _target_set(url: str, stop: threading.Event) -> None:
    """Publishes a trial's target set twice a second (as psvf launch does), so psvf-fixture filters φ."""
    import lcm

    from psvf.runtime.launch import target_set_from_trial
    lc = lcm.LCM(url)
    ts = target_set_from_trial({"trial_id": 1, "c_tau": 0.5, "cube": {"center": [0.55, 0.15, 0.45], "half_size": 0.05}})
    while not stop.is_set():
        ts.utime = int(time.time() * 1e6)
        lc.publish("PSVF_TARGET_SET", ts.encode())
        stop.wait(0.5)


def round_(seconds: float, realtime: bool, with_view: bool, chromium) -> dict:
    from psvf.runtime import ports
    url = ports.private_url()
    out: dict = {}
    stop = threading.Event()
    feeder = threading.Thread(target=_target_set, args=(url, stop), daemon=True)
    feeder.start()
    view = page = None
    try:
        if with_view:
            view = subprocess.Popen([sys.executable, "-m", "psvf.cli", "view", "--lcm-url", url, "--port",
                                     str(B.free_port())], stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
            addr = None
            for line in view.stdout:
                if "watching" in line:
                    addr = line.rsplit(" ", 1)[1].strip()
                    break
            threading.Thread(target=view.stdout.read, daemon=True).start()
            page = chromium.new_page(viewport={"width": 800, "height": 500})
            watch = B.SceneWatch(page)
            B.open_view(page, addr, timeout=60)
        result: dict = {}
        loop = threading.Thread(target=lambda: result.update(runtime_loop.run(seconds, realtime, url, progress=False)))
        loop.start()
        t_start = time.monotonic()
        cpu0 = _cpu_seconds(view.pid) if view else 0.0
        per_second = []
        last = t_start
        while loop.is_alive():
            if page is not None:
                page.wait_for_timeout(250)          # lets Playwright deliver the page's websocket frames
                now = time.monotonic()
                if now - last >= 1.0 and 2.0 < now - t_start < seconds - 0.5:
                    per_second.append(watch.update_rate(1.0))
                    last = now
            else:
                time.sleep(0.25)
        wall = time.monotonic() - t_start
        if view:
            out["view_cpu_percent"] = 100.0 * (_cpu_seconds(view.pid) - cpu0) / wall
            out["view_updates_hz_median"] = float(np.median(per_second)) if per_second else 0.0
            out["view_updates_hz_min"] = float(np.min(per_second)) if per_second else 0.0
        out["jitter_p99_us"] = result["hal"]["jitter_us"]["p99"]
        out["jitter_p50_us"] = result["hal"]["jitter_us"]["p50"]
        out["round_trip_p99_us"] = result["hal"]["latency_us"]["p99"]
        out["with_view"] = with_view
    finally:
        stop.set()
        if page is not None:
            page.close()
        if view is not None:
            view.terminate()
            view.wait(timeout=10)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=20.0, help="length of each round, s")
    ap.add_argument("--rounds", type=int, default=2, help="rounds per condition (alternating)")
    ap.add_argument("--no-realtime", action="store_true", help="do not ask for SCHED_FIFO")
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    rows = []
    with B.browser(800, 500) as chromium:
        plan = [w for _ in range(args.rounds) for w in (False, True)]
        for with_view in tqdm(plan, desc="rounds (without / with the view)", unit="round"):
            rows.append(round_(args.seconds, not args.no_realtime, with_view, chromium))
    without = [r for r in rows if not r["with_view"]]
    with_ = [r for r in rows if r["with_view"]]
    j0 = float(np.median([r["jitter_p99_us"] for r in without]))
    j1 = float(np.median([r["jitter_p99_us"] for r in with_]))
    print(f"{args.rounds} rounds of {args.seconds:.0f} s per condition, realtime={not args.no_realtime}")
    for r in rows:
        extra = (f"  view: {r['view_updates_hz_median']:.1f} Hz median ({r['view_updates_hz_min']:.1f} min), "
                 f"CPU {r['view_cpu_percent']:.1f} %") if r["with_view"] else ""
        print(f"{'with' if r['with_view'] else 'without':8s} view: jitter p50 {r['jitter_p50_us']:.1f} us  "
              f"p99 {r['jitter_p99_us']:.1f} us  round trip p99 {r['round_trip_p99_us']:.1f} us{extra}")
    print(f"jitter p99 median: without {j0:.1f} us, with {j1:.1f} us, ratio {j1 / j0:.3f}")
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"rows": rows, "jitter_p99_without_us": j0, "jitter_p99_with_us": j1}, f, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
