"""Leak check of one runtime process: it runs under valgrind memcheck (--leak-check=full) beside
the other two, while every channel is fuzzed (psvf.runtime.fuzz), and exits on SIGTERM so valgrind
reports what it never freed.

    .venv/bin/python bench/runtime_leak_check.py psvf-wam-control --seconds 20   # log: /tmp/vg_<name>.txt
"""
from __future__ import annotations

import argparse
import random
import re
import signal
import subprocess
import sys
import time

import lcm
from tqdm import tqdm

from psvf.runtime import fuzz, paths, ports

NODES = ("psvf-hal", "psvf-wam-control", "psvf-fixture")
ARGS = {"psvf-hal": ["--positioner", "sim", "--input", "sim", "--input-axes", "1,0,0,0,0,0"],
        "psvf-wam-control": [], "psvf-fixture": []}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("node", choices=NODES)
    ap.add_argument("--seconds", type=float, default=20.0, help="fuzz duration")
    ap.add_argument("--log", default=None, help="valgrind log (default /tmp/vg_<node>.txt)")
    args = ap.parse_args()
    if not args.seconds > 0:
        ap.error("--seconds must be > 0")
    log = args.log or f"/tmp/vg_{args.node}.txt"
    url = ports.private_url()
    procs = []
    for name in NODES:
        argv = [str(paths.find_binary(name)), "--lcm-url", url, *ARGS[name]]
        if name == args.node:
            argv = ["valgrind", "--leak-check=full", "--show-leak-kinds=all", f"--log-file={log}", *argv]
        procs.append(subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
    time.sleep(8.0)  # valgrind's start-up
    lc = lcm.LCM(url)
    types = fuzz.channel_types(NODES)
    nan = fuzz.nan_encodings(types)
    fingerprints = {ch: cls._get_packed_fingerprint() for ch, cls in types.items()}
    rng = random.Random(2)
    sent = 0
    with tqdm(total=int(args.seconds), unit="s", desc="fuzz") as bar:
        t0 = time.monotonic()
        while (el := time.monotonic() - t0) < args.seconds:
            for ch in types:
                lc.publish(ch, fuzz.random_datagram(rng, fingerprints[ch]))
                sent += 1
                if ch in nan:
                    lc.publish(ch, nan[ch])
                    sent += 1
            bar.n = int(el)
            bar.refresh()
            time.sleep(0.01)
    for p in procs:
        p.send_signal(signal.SIGTERM)
    codes = [p.wait(timeout=120) for p in procs]
    text = open(log).read()
    summary = [ln.split("== ", 1)[1] for ln in text.splitlines()
               if re.search(r"(total heap usage|definitely lost|indirectly lost|possibly lost|still reachable):", ln)]
    print(f"fuzz messages sent: {sent}; exit codes: {dict(zip(NODES, codes))}")
    print("\n".join(summary))
    return 0 if all(c == 0 for c in codes) else 1


if __name__ == "__main__":
    sys.exit(main())
