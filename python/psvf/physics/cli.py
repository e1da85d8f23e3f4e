"""``psvf grasp check`` (label grasp poses with the physics check) and ``psvf grasp compare``
(the antipodal check against physics on the grasp generator's candidates)."""
from __future__ import annotations

import argparse
import os
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np

#: The physics-verified grasp set shipped with psvf (the held poses of the shipped set).
PHYSICS_GRASP_SET = "data/grasp/mug_grasps_physics.txt"


def _error(msg: str) -> int:
    print(f"psvf: error: {msg}", file=sys.stderr)
    return 2


def _common(p) -> None:
    p.add_argument("--config", default=None, help="physics config: a shipped name (bh8_282) or a TOML path (default: bh8_282)")
    p.add_argument("--workers", type=int, default=None, help="worker processes (default: all cores)")
    p.add_argument("--no-figures", action="store_true", help="write only the tables")


def register(subparsers) -> None:
    """Adds ``grasp check`` and ``grasp compare`` to the ``psvf`` parser."""
    g = subparsers.add_parser("grasp", help="grasps under physics (MuJoCo): check, compare",
                              description="Physics grasp checks of the Barrett Hand BH8-282 in MuJoCo.")
    sub = g.add_subparsers(dest="grasp_command", metavar="SUBCOMMAND")
    c = sub.add_parser("check", help="label every pose of a grasp-pose file: held, drop or collision",
                       description="Closes the hand at every palm pose of FILE, applies gravity and a 1 g shake, "
                                   "and writes DIR/labels.csv (one row per pose, column outcome) and DIR/outcomes.png.")
    c.add_argument("--grasps", default=None, help="grasp pose list (default: data/grasp/mug_grasps.txt)")
    c.add_argument("--object", default="mug", help="mug or cylinder (default: %(default)s)")
    c.add_argument("--out", default="out/grasp-check", help="output directory (default: %(default)s)")
    c.add_argument("--write-set", default=None, metavar="FILE",
                   help="also write the held poses as a pose list to FILE (how data/grasp/mug_grasps_physics.txt is made)")
    _common(c)
    c.set_defaults(func=run_check)
    k = sub.add_parser("compare", help="antipodal check vs physics on the grasp generator's candidates",
                       description="Labels the grasp generator's candidate poses (configs/grasp/mug.toml) with the "
                                   "antipodal check and with physics; writes DIR/confusion.md, DIR/candidates.csv and "
                                   "figures of disagreements.")
    k.add_argument("--out", default="out/grasp-compare", help="output directory (default: %(default)s)")
    k.add_argument("--examples", type=int, default=3, help="disagreements drawn per kind (default: %(default)s)")
    _common(k)
    k.set_defaults(func=run_compare)
    g.set_defaults(func=lambda args: (g.print_help(), 2)[1])


def _workers(args) -> int | None:
    w = args.workers if args.workers is not None else (os.cpu_count() or 1)
    return w if isinstance(w, int) and w >= 1 else None


def _load_cfg(args):
    from .config import load_config
    return load_config(args.config)


def run_check(args: argparse.Namespace) -> int:
    from ..grasp.config import load_config as load_grasp
    from ..grasp.sim import GraspPoses
    from .figures import figure_outcomes
    from .label import label_poses, write_labels_csv
    from .mjcf import OBJECTS

    if args.object not in OBJECTS:
        return _error(f"--object: expected one of {', '.join(OBJECTS)}, got {args.object!r}")
    workers = _workers(args)
    if workers is None:
        return _error(f"--workers: expected a positive integer, got {args.workers}")
    try:
        cfg = _load_cfg(args)
    except (OSError, ValueError, TypeError) as err:
        return _error(f"--config: {err}")
    try:
        poses = GraspPoses.load(args.grasps)
    except (OSError, ValueError) as err:
        return _error(f"--grasps: cannot read {args.grasps or 'the shipped grasp set'}: {err}")
    if len(poses) == 0:
        return _error(f"--grasps: {args.grasps} holds no poses")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    results = label_poses(poses.positions, poses.quats, args.object, cfg, workers=workers, progress=True)
    elapsed = time.perf_counter() - t0
    write_labels_csv(out / "labels.csv", poses.positions, poses.quats, results)
    counts = Counter(r.outcome for r in results)
    print(f"{len(results)} poses on {workers} worker(s) in {elapsed:.1f} s ({len(results) / elapsed:.1f} checks/s): "
          + ", ".join(f"{k} {counts.get(k, 0)}" for k in ("held", "drop", "collision")) + f" -> {out / 'labels.csv'}")
    if args.write_set:
        from ..grasp.io import write_pose_list
        held = np.array([r.outcome == "held" for r in results])
        src = args.grasps or "data/grasp/mug_grasps.txt"
        header = ["psvf physics-verified mug grasp set: the poses of " + src + " that the MuJoCo check holds",
                  "palm frame: z = palm normal (toward the mug), x = thumb direction; quaternion x y z w",
                  f"made by: psvf grasp check --grasps {src} --object {args.object} --write-set {args.write_set}",
                  f"config: {cfg.source}",
                  f"poses: {int(held.sum())} held of {len(held)} (drop {counts.get('drop', 0)}, "
                  f"collision {counts.get('collision', 0)})",
                  "columns: x y z qx qy qz qw region"]
        region = poses.region[held] if poses.region is not None else None
        write_pose_list(args.write_set, poses.positions[held], poses.quats[held], header=header, region=region)
        print(f"wrote {int(held.sum())} held poses to {args.write_set}")
    if not args.no_figures:
        figure_outcomes(out / "outcomes.png", args.object, cfg, load_grasp().mug, poses.positions, poses.quats,
                        [r.outcome for r in results])
        print(f"figure: {out / 'outcomes.png'}")
    return 0


def confusion_markdown(antipodal: np.ndarray, outcomes: list[str]) -> str:
    """Markdown confusion matrix: rows antipodal pass/fail, columns physics held/drop/collision."""
    outcomes = np.asarray(outcomes)
    head = "| antipodal \\ physics | held | drop | collision | total |\n|---|---|---|---|---|\n"
    rows = []
    for label, sel in (("pass", antipodal), ("fail", ~antipodal)):
        cells = [int(np.sum(sel & (outcomes == o))) for o in ("held", "drop", "collision")]
        rows.append(f"| {label} | " + " | ".join(map(str, cells)) + f" | {int(sel.sum())} |")
    cols = [int(np.sum(outcomes == o)) for o in ("held", "drop", "collision")]
    rows.append("| total | " + " | ".join(map(str, cols)) + f" | {len(outcomes)} |")
    return head + "\n".join(rows) + "\n"


def run_compare(args: argparse.Namespace) -> int:
    from ..grasp.config import load_config as load_grasp
    from ..grasp.generator import REGIONS, _candidates, standoff_ok
    from ..grasp.mug import Mug
    from ..grasp.quality import grasp_quality
    from .check import GraspChecker
    from .figures import figure_closed_hands, figure_outcomes
    from .label import label_poses, write_labels_csv

    workers = _workers(args)
    if workers is None:
        return _error(f"--workers: expected a positive integer, got {args.workers}")
    if args.examples < 0:
        return _error(f"--examples: expected a non-negative integer, got {args.examples}")
    try:
        cfg = _load_cfg(args)
    except (OSError, ValueError, TypeError) as err:
        return _error(f"--config: {err}")
    gcfg = load_grasp()
    mug = Mug(gcfg.mug)
    p, q, region = _candidates(mug, gcfg, np.random.default_rng(gcfg.generator.seed))
    keep = standoff_ok(mug, gcfg, p)
    p, q, region = p[keep], q[keep], region[keep]
    antipodal = grasp_quality(mug, gcfg.hand, p, q, gcfg.generator.march_step).passed
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    results = label_poses(p, q, "mug", cfg, workers=workers, progress=True)
    elapsed = time.perf_counter() - t0
    outcomes = [r.outcome for r in results]
    write_labels_csv(out / "candidates.csv", p, q, results)
    text = [f"# Antipodal check vs physics on {len(p)} grasp candidates\n",
            "Candidates: the grasp generator's (configs/grasp/mug.toml, seed "
            f"{gcfg.generator.seed}) with the palm at the standoff; physics: psvf grasp check "
            f"({cfg.source}).\n", confusion_markdown(antipodal, outcomes)]
    for k, name in enumerate(REGIONS):
        sel = region == k
        text += [f"\n## {name} ({int(sel.sum())} candidates)\n",
                 confusion_markdown(antipodal[sel], [o for o, s in zip(outcomes, sel) if s])]
    text.append(f"\nPhysics labelling: {len(p)} checks on {workers} worker(s) in {elapsed:.1f} s.\n")
    (out / "confusion.md").write_text("".join(text))
    print("".join(text))
    if not args.no_figures:
        figure_outcomes(out / "candidates.png", "mug", cfg, gcfg.mug, p, q, outcomes,
                        title=f"{len(p)} candidates by physics outcome")
        from .figures import figure_cylinder_cases
        figure_cylinder_cases(out / "cylinder_cases.png", GraspChecker("cylinder", cfg))
        print(f"figure: {out / 'cylinder_cases.png'}")
        oc = np.asarray(outcomes)
        checker = GraspChecker("mug", cfg)
        for name, sel in (("antipodal-pass_physics-drop", antipodal & (oc == "drop")),
                          ("antipodal-pass_physics-collision", antipodal & (oc == "collision")),
                          ("antipodal-fail_physics-held", ~antipodal & (oc == "held"))):
            idx = np.flatnonzero(sel)[: args.examples]
            if len(idx):
                cases = [(f"#{i} {REGIONS[region[i]]}: {results[i].outcome}"
                          + (f" ({results[i].phase})" if results[i].phase else ""), p[i], q[i]) for i in idx]
                figure_closed_hands(out / f"{name}.png", checker, cases, gcfg.mug)
                print(f"figure: {out / (name + '.png')}")
    return 0
