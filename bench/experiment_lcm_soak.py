"""Soak: one full subject (80 trials) of the experiment over the LCM backend in real time, with
``psvf-fixture`` killed (SIGKILL) 5 times during it.

    nice -n 10 .venv/bin/python bench/experiment_lcm_soak.py [--kills 5] [--trials 80] [--out DIR]

Runs ``psvf experiment run --backend lcm`` as a child process on a private LCM port (ttl=0),
kills the fixture process at spread-out points of the session (each time a random 0.5-3 s into a
trial), and checks afterwards: the command exits 0, every trial 1..N is in trials.csv exactly once
(0 lost, 0 duplicated), each killed trial is marked in the ``faults`` column, no other trial is,
and the session verifies. Prints a JSON summary (the numbers in docs/reliability.md).
"""
from __future__ import annotations

import argparse
import json
import os
import random
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def descendants(pid: int) -> list[int]:
    out, todo = [], [pid]
    while todo:
        p = todo.pop()
        try:
            for task in Path(f"/proc/{p}/task").iterdir():
                kids = [int(x) for x in (task / "children").read_text().split()]
                out += kids
                todo += kids
        except FileNotFoundError:
            pass
    return out


def comm(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/comm").read_text().strip()
    except FileNotFoundError:
        return ""


def committed(out: Path) -> int:
    return len(list((out / "records").rglob("*.json"))) if (out / "records").is_dir() else 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=80)
    ap.add_argument("--kills", type=int, default=5)
    ap.add_argument("--out", type=Path, default=None, help="session directory (default: a temporary one)")
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args(argv)
    rng = random.Random(args.seed)
    out = args.out or Path(tempfile.mkdtemp(prefix="psvf-soak-")) / "session"
    port = 20000 + (os.getpid() * 7919) % 12000          # private, below the ephemeral range
    cmd = [sys.executable, "-m", "psvf.cli", "experiment", "run", "--backend", "lcm", "--subjects", "1",
           "--trials", str(args.trials), "--out", str(out), "--quiet",
           "--lcm-url", f"udpm://239.255.76.67:{port}?ttl=0"]
    t0 = time.monotonic()
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    # kill points spread over the session: after 10 %, 30 %, ... of the trials
    at = [max(1, round(args.trials * (0.1 + 0.8 * k / max(1, args.kills - 1)))) for k in range(args.kills)]
    kills = []
    try:
        for n in at:
            while committed(out) < n and proc.poll() is None:
                time.sleep(0.1)
            if proc.poll() is not None:
                break
            time.sleep(rng.uniform(0.5, 3.0))                # into the next trial
            pids = [p for p in descendants(proc.pid) if comm(p) == "psvf-fixture"]
            if len(pids) != 1:
                raise SystemExit(f"expected one psvf-fixture under the session, found {pids}")
            trial = committed(out) + 1                        # the trial in progress
            os.kill(pids[0], signal.SIGKILL)
            kills.append({"trial": trial, "pid": pids[0], "t": round(time.monotonic() - t0, 1)})
            print(f"killed psvf-fixture (pid {pids[0]}) during trial {trial} at {kills[-1]['t']} s", file=sys.stderr)
        stdout, stderr = proc.communicate(timeout=3600)
    finally:
        if proc.poll() is None:
            proc.kill()
    elapsed = time.monotonic() - t0

    from psvf.experiment.session import Session, read_rows
    rows = read_rows(out / "trials.csv")
    keys = [(r["subject"], r["trial"]) for r in rows]
    expected = [(1, t) for t in range(1, args.trials + 1)]
    marked = sorted(r["trial"] for r in rows if r["faults"])
    killed = sorted({k["trial"] for k in kills})
    try:
        Session(out).verify(repair=False)
        verified = "ok"
    except ValueError as e:
        verified = str(e)
    summary = {
        "exit_status": proc.returncode, "elapsed_s": round(elapsed, 1), "trials": len(rows),
        "lost": len(set(expected) - set(keys)), "duplicated": len(keys) - len(set(keys)),
        "kills": kills, "killed_trials": killed, "marked_trials": marked,
        "faults": {r["trial"]: r["faults"] for r in rows if r["faults"]},
        "success_rate": round(sum(r["success"] for r in rows) / max(1, len(rows)), 3),
        "verify": verified, "session": str(out),
    }
    print(json.dumps(summary, indent=1))
    ok = (proc.returncode == 0 and summary["lost"] == 0 and summary["duplicated"] == 0 and len(kills) == args.kills
          and marked == killed and verified == "ok")
    if not ok:
        print(stderr[-3000:], file=sys.stderr)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
