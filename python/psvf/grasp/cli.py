"""``psvf grasp-sim``: the grasp-pose manifold sweep of paper section III-C (table and figures)."""
from __future__ import annotations

import argparse
import time
from pathlib import Path

from .._resources import shipped_file

#: Grasp sets ``--sets`` names: "antipodal" is ``--grasps`` (default the shipped set, which passed the
#: antipodal check), "physics" the shipped set's poses that the MuJoCo check holds (psvf grasp check).
SETS = {"antipodal": "data/grasp/mug_grasps.txt", "physics": "data/grasp/mug_grasps_physics.txt"}


def register(subparsers) -> None:
    """Adds ``grasp-sim`` to the ``psvf`` parser."""
    p = subparsers.add_parser(
        "grasp-sim",
        help="grasp-pose manifold simulation: steps to convergence over c_tau (paper Table I)",
        description="Runs c_tau x seeds x methods of the grasp-manifold simulation and writes "
                    "DIR/steps.csv, DIR/table.md and PNG figures.")
    p.add_argument("--seeds", type=int, default=None, help="number of command seeds 0..N-1 (default: config, 10)")
    p.add_argument("--out", default="out/grasp", help="output directory (default: %(default)s)")
    from .._resources import config_names

    p.add_argument("--config", default=None, metavar="NAME|PATH",
                   help="a shipped grasp config (" + (", ".join(config_names("grasp")) or "none") +
                        ") or a TOML file (default: mug)")
    p.add_argument("--grasps", default=None, help="grasp pose list (default: data/grasp/mug_grasps.txt)")
    p.add_argument("--sets", default="antipodal,physics",
                   help="comma-separated grasp sets swept side by side: antipodal (--grasps, default the shipped "
                        "set), physics (its physics-verified subset, data/grasp/mug_grasps_physics.txt) "
                        "(default: %(default)s)")
    p.add_argument("--methods", default="greedy,cone", help="comma-separated methods (default: %(default)s)")
    p.add_argument("--threads", type=int, default=0, help="worker threads (default: all cores)")
    p.add_argument("--no-figures", action="store_true", help="write only the tables")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from .config import load_config
    from .figures import all_figures
    from .report import markdown_table, summarize, write_steps_csv
    from .sim import GraspPoses, run_sweep

    from .sim import METHODS

    methods = [m.strip() for m in args.methods.split(",") if m.strip()]
    bad = [m for m in methods if m not in METHODS]
    if not methods or bad:
        raise SystemExit(f"--methods: expected a comma-separated list of {', '.join(METHODS)}, got {args.methods!r}")
    cfg = load_config(args.config)   # a ConfigError names the file, the key and the line
    try:
        poses = GraspPoses.load(args.grasps)
    except (OSError, ValueError) as err:
        raise SystemExit(f"--grasps: cannot read {args.grasps or 'the shipped grasp set'}: {err}") from None
    sets = [x.strip() for x in args.sets.split(",") if x.strip()]
    if not sets or any(x not in SETS for x in sets) or len(set(sets)) != len(sets):
        raise SystemExit(f"--sets: expected a comma-separated list of {', '.join(SETS)}, got {args.sets!r}")
    pose_sets = {}
    for name in sets:
        pose_sets[name] = poses if name == "antipodal" else GraspPoses.load(shipped_file(SETS[name]))
    seeds = range(cfg.sim.seeds if args.seeds is None else args.seeds)
    if len(seeds) < 1:
        raise SystemExit("--seeds: must be at least 1")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    rows = []
    for name, ps in pose_sets.items():
        for r in run_sweep(ps, cfg, seeds=seeds, methods=methods, threads=args.threads, progress=True):
            rows.append(r if name == sets[0] else dict(r, method=f"{r['method']} [{name}]"))
    elapsed = time.perf_counter() - t0
    summary = summarize(rows)
    write_steps_csv(out / "steps.csv", rows)
    table = markdown_table(summary, cfg.sim.steps)
    described = "; ".join(f"{name} {len(ps)} poses" + (f" (columns [{name}])" if name != sets[0] else "")
                          for name, ps in pose_sets.items())
    (out / "table.md").write_text(
        f"# Grasp-manifold sweep: {described}, {len(seeds)} seeds, methods {', '.join(methods)}\n\n"
        + table + f"\nSweep time: {elapsed:.2f} s ({len(rows)} runs).\n")
    print(table)
    print(f"sweep: {len(rows)} runs in {elapsed:.2f} s -> {out / 'steps.csv'}, {out / 'table.md'}")
    if not args.no_figures:
        for f in all_figures(out, cfg, pose_sets[sets[0]], summary, method=methods[0]):
            print(f"figure: {f}")
    return 0
