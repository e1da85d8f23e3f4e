"""Soak of the distributed runtime (a script, not a CI test; results in docs/reliability.md).

`psvf launch` runs psvf-hal (sim WAM, a looping scripted gamepad that moves the palm back and
forth), psvf-wam-control and psvf-fixture under a restart policy, for --minutes. Meanwhile:

* fuzz on every channel: random datagrams (half behind the channel type's fingerprint) and
  NaN-filled valid messages (psvf.runtime.fuzz), --fuzz-rate rounds per second;
* every --kill-every seconds, `kill -9` of a random non-HAL process; the supervisor brings the
  arm to rest and restarts it.

Recorded: processes alive (sampled every second); joint commands of psvf-wam-control and the
torques psvf-hal applied (its WAM_STATE effort) that are non-finite or beyond the URDF's torque
limits; for each kill, the time until the arm is at rest (every |qd| < 0.02 rad/s in WAM_STATE);
the RSS of every process every second (a figure, and the slope per hour over the whole run and
over its last third).

    .venv/bin/python bench/runtime_soak.py --minutes 10 --json docs/benchmarks/runtime_soak.json \\
        --plot docs/img/runtime_soak_rss.png
"""
from __future__ import annotations

import argparse
import json
import math
import os
import random
import re
import signal
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import lcm
import numpy as np
import psvf_lcm
from tqdm import tqdm

import psvf.robots
from psvf.runtime import fuzz, messages, ports

REST = 0.02          # rad/s: at rest when every |qd| is below this
NON_HAL = ("wam_control", "fixture")
STATUS = {"hal": "psvf-hal", "wam_control": "psvf-wam-control", "fixture": "psvf-fixture"}

CONFIG = """
[lcm]
url = "{url}"
[launch]
healthy_timeout = 30.0
shutdown_timeout = 3.0
[supervisor]
on_exit = "restart"
max_restarts = 1000
restart_window = 60.0
backoff = 0.2
backoff_max = 2.0
[processes.hal]
binary = "psvf-hal"
args = ["--positioner", "sim", "--input", "sim", "--input-script", "{script}", "--input-loop"]
[processes.wam_control]
binary = "psvf-wam-control"
[processes.fixture]
binary = "psvf-fixture"
[trial]
trial_id = 1
c_tau = 0.5
cube = {{ center = [0.55, 0.15, 0.45], half_size = 0.05 }}
"""


def write_script(path: Path, period: float = 8.0) -> None:
    """A looping gamepad recording: the left stick up and down (and the right stick a little),
    so the palm moves back and forth for as long as the soak runs."""
    rows = []
    for k in range(int(period * 20) + 1):
        t = k / 20.0
        s = math.sin(2 * math.pi * t / period)
        rows.append(f"{t:.3f},{s:.4f},{0.5 * math.cos(2 * math.pi * t / period):.4f},0,0,0,0")
    path.write_text("\n".join(rows) + "\n")


def rss_kb(pid: int) -> int | None:
    try:
        with open(f"/proc/{pid}/status") as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1])
    except OSError:
        return None
    return None


def alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().split()[2] != "Z"
    except OSError:
        return False


class Recorder:
    """Subscribes to the joint commands, joint states and heartbeats; keeps only what is needed."""

    def __init__(self, url: str, tau_max: np.ndarray):
        self.lc = lcm.LCM(url)
        self.tau_max = tau_max
        self.lock = threading.Lock()
        self.commands = 0
        self.bad_commands = []      # (time, reason) of wam-control commands non-finite or beyond limits
        self.applied = 0
        self.bad_applied = []       # the same for the torques the HAL applied
        self.hal_instance = None
        self.states: list[tuple[float, float]] = []  # (time, max |qd|) of the HAL's states
        self.statuses: dict[str, psvf_lcm.status_t] = {}
        self._stop = threading.Event()
        self.lc.subscribe("WAM_COMMAND", self._on_cmd)
        self.lc.subscribe("WAM_STATE", self._on_state)
        self.lc.subscribe("PSVF_STATUS_.*", self._on_status)
        self.thread = threading.Thread(target=self._loop, daemon=True)
        self.thread.start()

    def _check(self, values) -> str | None:
        v = np.asarray(values, dtype=float)
        if v.shape != self.tau_max.shape:
            return "shape"
        if not np.isfinite(v).all():
            return "non-finite"
        if (np.abs(v) > self.tau_max * (1 + 1e-9)).any():
            return "beyond limit"
        return None

    def _on_cmd(self, ch, data):
        try:
            m = psvf_lcm.joint_command_t.decode(data)
        except Exception:
            return
        if m.seq == fuzz.MARK or m.state_seq <= 0:
            return  # the fuzzer's own (NaN-filled) or random bytes that happened to decode
        with self.lock:
            self.commands += 1
            if (r := self._check(m.torque)) is not None:
                self.bad_commands.append((time.time(), r))

    def _on_state(self, ch, data):
        try:
            m = psvf_lcm.joint_state_t.decode(data)
        except Exception:
            return
        with self.lock:
            if self.hal_instance is None or m.instance_id != self.hal_instance or m.seq == fuzz.MARK:
                return
            self.applied += 1
            if (r := self._check(m.effort)) is not None:
                self.bad_applied.append((time.time(), r))
            self.states.append((time.time(), float(np.max(np.abs(m.velocity)))))

    def _on_status(self, ch, data):
        try:
            s = psvf_lcm.status_t.decode(data)
        except Exception:
            return
        with self.lock:
            if s.instance_id == 0:
                return
            self.statuses[s.process] = s
            if s.process == "psvf-hal":
                self.hal_instance = s.instance_id

    def _loop(self):
        while not self._stop.is_set():
            self.lc.handle_timeout(20)

    def close(self):
        self._stop.set()
        self.thread.join(timeout=2)


def fuzzer(url: str, rate: float, stop: threading.Event, counts: dict) -> None:
    lc = lcm.LCM(url)
    types = fuzz.channel_types(STATUS.values())
    nan = fuzz.nan_encodings(types)
    fingerprints = {ch: cls._get_packed_fingerprint() for ch, cls in types.items()}
    rng = random.Random(1)
    while not stop.is_set():
        for ch in types:
            lc.publish(ch, fuzz.random_datagram(rng, fingerprints[ch]))
            counts["sent"] += 1
            if ch in nan:
                lc.publish(ch, nan[ch])
                counts["sent"] += 1
        stop.wait(1.0 / rate)


def slope_mb_per_hour(t: np.ndarray, kb: np.ndarray) -> float:
    if len(t) < 3:
        return float("nan")
    return float(np.polyfit(t / 3600.0, kb / 1024.0, 1)[0])


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--minutes", type=float, default=10.0)
    ap.add_argument("--kill-every", type=float, default=30.0, help="s between kill -9 of a non-HAL process")
    ap.add_argument("--fuzz-rate", type=float, default=100.0, help="fuzz rounds (every channel) per second")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", default=None)
    ap.add_argument("--plot", default=None)
    args = ap.parse_args()
    if not args.minutes > 0 or not args.kill_every > 0 or not args.fuzz_rate > 0:
        ap.error("--minutes, --kill-every and --fuzz-rate must be > 0")

    tmp = Path(tempfile.mkdtemp(prefix="psvf_soak_"))
    script = tmp / "gamepad.csv"
    write_script(script)
    url = ports.private_url()
    cfg = tmp / "soak.toml"
    cfg.write_text(CONFIG.format(url=url, script=script))
    tau_max = np.asarray(psvf.robots.load("wam").tau_max, dtype=float)
    rec = Recorder(url, tau_max)

    launcher = subprocess.Popen([sys.executable, "-m", "psvf.cli", "launch", str(cfg)], stderr=subprocess.PIPE,
                                text=True)
    pids: dict[str, int] = {}
    log: list[str] = []
    healthy = threading.Event()

    def read_log():
        for line in launcher.stderr:
            log.append(line)
            if m := re.search(r"started (\w+) \(pid (\d+)\)", line):
                pids[m.group(1)] = int(m.group(2))
            if "all processes healthy" in line:
                healthy.set()

    threading.Thread(target=read_log, daemon=True).start()
    if not healthy.wait(60):
        launcher.kill()
        print("".join(log), file=sys.stderr)
        return 1

    stop = threading.Event()
    counts = {"sent": 0}
    fz = threading.Thread(target=fuzzer, args=(url, args.fuzz_rate, stop, counts), daemon=True)
    fz.start()
    rng = random.Random(args.seed)
    t0 = time.time()
    duration = args.minutes * 60.0
    rss: dict[str, list[tuple[float, int, int]]] = {n: [] for n in STATUS}   # name -> (t, pid, kB)
    alive_samples = []           # (t, number of the three processes alive)
    kills = []                   # dicts: victim, t_kill, moving, time_to_rest
    next_kill = t0 + args.kill_every
    next_sample = t0
    with tqdm(total=int(duration), unit="s", desc="soak") as bar:
        while (now := time.time()) - t0 < duration:
            if launcher.poll() is not None:
                print("launcher exited early:\n" + "".join(log[-20:]), file=sys.stderr)
                break
            if now >= next_sample:
                n_alive = 0
                for name in STATUS:
                    pid = pids.get(name)
                    if pid and alive(pid):
                        n_alive += 1
                        if (kb := rss_kb(pid)) is not None:
                            rss[name].append((now - t0, pid, kb))
                alive_samples.append((now - t0, n_alive))
                next_sample += 1.0
                bar.update(1)
            if now >= next_kill:
                victim = rng.choice(NON_HAL)
                pid = pids[victim]
                with rec.lock:
                    recent = [v for t, v in rec.states[-10:]]
                moving = bool(recent) and max(recent) >= REST
                os.kill(pid, signal.SIGKILL)
                kills.append({"victim": victim, "pid": pid, "t_kill": time.time(), "moving": moving})
                next_kill += args.kill_every
            time.sleep(0.05)
    stop.set()
    fz.join(timeout=5)
    launcher.send_signal(signal.SIGINT)
    try:
        rc = launcher.wait(timeout=30)
    except subprocess.TimeoutExpired:
        launcher.kill()
        rc = launcher.wait()
    time.sleep(0.5)
    rec.close()
    left = [p for p in pids.values() if alive(p)]

    # Time from each kill to the arm at rest, from the HAL's own joint states.
    states = np.array(rec.states) if rec.states else np.zeros((0, 2))
    for k in kills:
        after = states[states[:, 0] > k["t_kill"]]
        at_rest = after[after[:, 1] < REST]
        k["time_to_rest"] = float(at_rest[0, 0] - k["t_kill"]) if len(at_rest) else None
        k["restarted"] = any(re.search(rf"{k['victim']} restarted and healthy", ln) for ln in log)
        k["t_kill"] = round(k["t_kill"] - t0, 3)
    rest_times = [k["time_to_rest"] for k in kills if k["moving"] and k["time_to_rest"] is not None]

    summary = {
        "minutes": args.minutes, "kill_every_s": args.kill_every, "fuzz_messages_sent": counts["sent"],
        "launcher_exit": rc, "processes_left_after_stop": len(left),
        "alive_min": min((n for _, n in alive_samples), default=0),
        "alive_all_fraction": float(np.mean([n == 3 for _, n in alive_samples])) if alive_samples else 0.0,
        "restarts": sum(1 for ln in log if "restarted and healthy" in ln),
        "kills": kills,
        "time_to_rest_s": {"n": len(rest_times), "median": float(np.median(rest_times)) if rest_times else None,
                           "max": float(np.max(rest_times)) if rest_times else None},
        "joint_commands": rec.commands, "bad_joint_commands": len(rec.bad_commands),
        "applied_torques": rec.applied, "bad_applied_torques": len(rec.bad_applied),
        "rss": {},
    }
    for name, series in rss.items():
        if not series:
            continue
        arr = np.array(series, dtype=float)
        # The longest-lived instance (the HAL is never killed; the others restart with fresh memory).
        pid_vals, pid_counts = np.unique(arr[:, 1], return_counts=True)
        seg = arr[arr[:, 1] == pid_vals[np.argmax(pid_counts)]]
        third = seg[seg[:, 0] >= seg[0, 0] + (seg[-1, 0] - seg[0, 0]) * 2 / 3]
        summary["rss"][name] = {
            "start_mb": seg[0, 2] / 1024, "end_mb": seg[-1, 2] / 1024, "instance_seconds": seg[-1, 0] - seg[0, 0],
            "slope_mb_per_hour": slope_mb_per_hour(seg[:, 0], seg[:, 2]),
            "slope_last_third_mb_per_hour": slope_mb_per_hour(third[:, 0], third[:, 2]),
        }
    print(json.dumps({k: v for k, v in summary.items() if k != "kills"}, indent=1))
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps(summary, indent=1) + "\n")
    if args.plot:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, (a1, a2) = plt.subplots(2, 1, figsize=(9, 6.5), gridspec_kw={"height_ratios": [3, 1.3]})
        for name, series in rss.items():
            if series:
                arr = np.array(series, dtype=float)
                a1.plot(arr[:, 0], arr[:, 2] / 1024, ".", ms=2, label=STATUS[name])
        for k in kills:
            a1.axvline(k["t_kill"], color="0.85", lw=0.8, zorder=0)
        a1.set_ylabel("RSS (MB)")
        a1.set_title(f"runtime soak: {args.minutes:g} min, fuzz on every channel, kill -9 every "
                     f"{args.kill_every:g} s (grey lines)")
        a1.legend(markerscale=5)
        xs = [k["t_kill"] for k in kills if k["time_to_rest"] is not None]
        ys = [1e3 * k["time_to_rest"] for k in kills if k["time_to_rest"] is not None]
        cs = ["C1" if k["victim"] == "wam_control" else "C2" for k in kills if k["time_to_rest"] is not None]
        a2.scatter(xs, ys, c=cs, s=18)
        a2.set_xlabel("time (s)")
        a2.set_ylabel("kill → arm at rest (ms)")
        a2.set_xlim(a1.get_xlim())
        fig.tight_layout()
        Path(args.plot).parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(args.plot, dpi=110)
    ok = (summary["bad_joint_commands"] == 0 and summary["bad_applied_torques"] == 0 and rc == 0 and not left)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
