"""The project's grasp-pose generator for a mug (stands in for GraspIt!, which is not available).

Candidates: points on the body's side, on the top cap and on the handle; the
palm centre is put ``standoff`` out along the outward surface normal, the palm
normal points back at the surface point, and the thumb direction is sampled
uniformly in the palm plane.  A candidate is kept when (a) the palm centre's
distance to the whole mug is the standoff (no other part of the mug is
nearer, and the palm is above the table z = 0) and (b) it passes the
antipodal closing check of :mod:`psvf.grasp.quality`.

Regenerate the shipped set with::

    python -m psvf.grasp.generator --config configs/grasp/mug.toml --out data/grasp/mug_grasps.txt
"""
from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .config import DEFAULT_CONFIG, DEFAULT_GRASP_SET, REPO_ROOT, GraspConfig, load_config
from .mug import Mug, palm_quaternion
from .quality import grasp_quality

#: region labels of the generated poses
REGIONS = ("body", "top", "handle")


@dataclass
class GraspSet:
    """Palm poses: positions (m, 3) in m, quaternions (m, 4) x, y, z, w, and region index (m,)."""

    positions: np.ndarray
    quats: np.ndarray
    region: np.ndarray

    def __len__(self) -> int:
        return len(self.positions)


def _candidates(mug: Mug, cfg: GraspConfig, rng: np.random.Generator):
    g = cfg.generator
    parts = [
        mug.sample_body(g.body_candidates, rng, g.rim_margin),
        mug.sample_top(g.top_candidates, rng),
        mug.sample_handle(g.handle_candidates, rng),
    ]
    pts = np.concatenate([x for x, _ in parts])
    nrm = np.concatenate([v for _, v in parts])
    region = np.concatenate([np.full(len(x), k) for k, (x, _) in enumerate(parts)])
    positions = pts + g.standoff * nrm
    normal = -nrm
    # thumb: uniform angle in the palm plane, from an arbitrary in-plane basis
    ref = np.where(np.abs(normal[:, 2:3]) < 0.9, np.array([[0.0, 0.0, 1.0]]), np.array([[1.0, 0.0, 0.0]]))
    e1 = np.cross(normal, ref)
    e1 /= np.linalg.norm(e1, axis=1, keepdims=True)
    e2 = np.cross(normal, e1)
    a = rng.uniform(0.0, 2 * np.pi, len(pts))
    thumb = np.cos(a)[:, None] * e1 + np.sin(a)[:, None] * e2
    return positions, palm_quaternion(normal, thumb), region


def standoff_ok(mug: Mug, cfg: GraspConfig, positions: np.ndarray, tol: float = 1e-6) -> np.ndarray:
    """True where the palm centre lies ``standoff`` (± tol) from the mug and above the table."""
    d = mug.sdf(positions)
    return (np.abs(d - cfg.generator.standoff) <= tol) & (positions[:, 2] >= 0.0)


def generate(cfg: GraspConfig | None = None) -> GraspSet:
    """Generates the grasp set of ``cfg`` (deterministic for ``cfg.generator.seed``)."""
    cfg = cfg or load_config()
    mug = Mug(cfg.mug)
    rng = np.random.default_rng(cfg.generator.seed)
    positions, quats, region = _candidates(mug, cfg, rng)
    keep = standoff_ok(mug, cfg, positions)
    keep &= grasp_quality(mug, cfg.hand, positions, quats, cfg.generator.march_step).passed
    return GraspSet(positions[keep], quats[keep], region[keep])


def main(argv: list[str] | None = None) -> int:
    from .io import write_pose_list

    ap = argparse.ArgumentParser(description="generate the mug grasp set (palm poses) and write it as a pose list")
    ap.add_argument("--config", default=str(DEFAULT_CONFIG), help="grasp config TOML (default: %(default)s)")
    ap.add_argument("--out", default=str(DEFAULT_GRASP_SET), help="output pose list (default: %(default)s)")
    args = ap.parse_args(argv)
    cfg = load_config(args.config)
    gs = generate(cfg)
    counts = ", ".join(f"{name} {int(np.sum(gs.region == k))}" for k, name in enumerate(REGIONS))
    def rel(path: str) -> str:
        try:
            return str(Path(path).resolve().relative_to(REPO_ROOT))
        except ValueError:
            return path

    header = [
        "psvf mug grasp set: Barrett Hand palm poses in the mug frame (m; quaternion x y z w, scalar last)",
        "palm frame: z = palm normal (toward the mug), x = thumb direction",
        f"generator: python -m psvf.grasp.generator --config {rel(args.config)} --out {rel(args.out)}",
        f"seed: {cfg.generator.seed}; standoff {cfg.generator.standoff} m; friction {cfg.hand.friction}",
        f"poses: {len(gs)} ({counts})",
        "columns: x y z qx qy qz qw region",
    ]
    write_pose_list(args.out, gs.positions, gs.quats, header=header, region=gs.region)
    print(f"wrote {len(gs)} grasp poses ({counts}) to {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
