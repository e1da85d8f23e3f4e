"""The simulated grasping experiment (paper section III-A) end to end, and its figures.

Runs a session of simulated subjects on the in-process pipeline (the simulated WAM through
its Cartesian velocity controller when built), writes its report, and copies the figures to
docs/img/ (experiment_error_translational.png, experiment_error_rotational.png,
experiment_replay.png — cf. paper Figs. 8, 9 and 7).

    .venv/bin/python examples/03_experiment.py [--subjects 9] [--trials 80] [--out DIR]
"""
from __future__ import annotations

import argparse
import shutil
import tempfile
from pathlib import Path

from psvf.experiment import config, report, runner

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--subjects", type=int, default=9)
    ap.add_argument("--trials", type=int, default=80)
    ap.add_argument("--out", type=Path, default=None, help="session directory (default: a temporary one)")
    ap.add_argument("--img", type=Path, default=ROOT / "docs" / "img")
    a = ap.parse_args()
    cfg = config.load_config(overrides={"session.subjects": a.subjects, "session.trials_per_subject": a.trials})
    tmp = None if a.out else tempfile.mkdtemp(prefix="psvf-experiment-")
    out = a.out or Path(tmp) / "session"
    try:
        runner.run_session(cfg, out)
        rep = report.write_report(out)
        a.img.mkdir(parents=True, exist_ok=True)
        for src, dst in (("error_vs_ctau_translational.png", "experiment_error_translational.png"),
                         ("error_vs_ctau_rotational.png", "experiment_error_rotational.png"),
                         ("replay_trajectories.png", "experiment_replay.png")):
            shutil.copyfile(out / "figures" / src, a.img / dst)
        print(rep.read_text())
        print(f"figures: {a.img}/experiment_*.png")
    finally:
        if tmp:
            shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
