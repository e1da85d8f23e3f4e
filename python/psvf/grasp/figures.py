"""Figures of the grasp-manifold simulation (like paper Figs. 11–14) and of the sweep."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from .config import MugConfig
from .mug import palm_axes
from .report import PAPER_TABLE_I


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def draw_mug(ax, mug: MugConfig, alpha: float = 0.25, color: str = "tab:brown") -> None:
    """Body cylinder and handle torus as translucent surfaces (mug frame = world frame, m)."""
    th = np.linspace(0, 2 * np.pi, 40)
    z = np.linspace(0, mug.body_height, 2)
    T, Z = np.meshgrid(th, z)
    ax.plot_surface(mug.body_radius * np.cos(T), mug.body_radius * np.sin(T), Z, color=color, alpha=alpha,
                    linewidth=0)
    r = np.linspace(0, mug.body_radius, 2)
    Rr, Tt = np.meshgrid(r, th)
    ax.plot_surface(Rr * np.cos(Tt), Rr * np.sin(Tt), np.full_like(Rr, mug.body_height), color=color, alpha=alpha,
                    linewidth=0)
    u, v = np.meshgrid(np.linspace(0, 2 * np.pi, 40), np.linspace(0, 2 * np.pi, 16))
    ring = mug.handle_major_radius + mug.handle_minor_radius * np.cos(v)
    x = mug.handle_center_x + ring * np.cos(u)
    zz = mug.handle_center_z + ring * np.sin(u)
    y = mug.handle_minor_radius * np.sin(v)
    outside = np.hypot(x, y) > mug.body_radius
    ax.plot_surface(np.where(outside, x, np.nan), y, zz, color=color, alpha=alpha, linewidth=0)


def draw_poses(ax, positions, quats, length: float = 0.015, color="tab:blue", normal_color="tab:red",
               thumb_color="tab:green", size: float = 6) -> None:
    """Palm centres (dots) with palm-normal (red) and thumb-direction (green) lines, like paper Fig. 11."""
    p = np.atleast_2d(positions)
    n, t = palm_axes(np.atleast_2d(quats))
    ax.scatter(p[:, 0], p[:, 1], p[:, 2], s=size, color=color, depthshade=False)
    for d, c in ((n, normal_color), (t, thumb_color)):
        seg = np.stack([p, p + length * d], axis=1)
        for s in seg:
            ax.plot(s[:, 0], s[:, 1], s[:, 2], color=c, linewidth=0.7)


def draw_hand(ax, position, quat, color="k") -> None:
    """A sketch of an open Barrett Hand: palm square, thumb (finger 3) and fingers 1, 2 (70 mm and 50 mm links)."""
    n, t = palm_axes(quat)
    y = np.cross(n, t)
    p = np.asarray(position)
    h = 0.04
    corners = np.array([p + h * (a * t + b * y) for a, b in ((1, 1), (1, -1), (-1, -1), (-1, 1), (1, 1))])
    ax.plot(corners[:, 0], corners[:, 1], corners[:, 2], color=color, linewidth=1.5)
    # open hand: proximal links splay out from the palm, distal links turn back in toward the
    # closing line (thumb on the +thumb side, fingers 1 and 2 on the other)
    for base, side in ((p + 0.025 * t, t), (p - 0.025 * t + 0.025 * y, -t), (p - 0.025 * t - 0.025 * y, -t)):
        mid = base + 0.070 * (0.77 * n + 0.64 * side)
        tip = mid + 0.050 * (0.8 * n - 0.6 * side)
        f = np.stack([base, mid, tip])
        ax.plot(f[:, 0], f[:, 1], f[:, 2], color=color, linewidth=2.0)


def _equal(ax, pts) -> None:
    pts = np.asarray(pts)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    c, r = 0.5 * (lo + hi), 0.5 * max(hi - lo) * 1.05
    ax.set_xlim(c[0] - r, c[0] + r)
    ax.set_ylim(c[1] - r, c[1] + r)
    ax.set_zlim(c[2] - r, c[2] + r)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")


def figure_grasp_set(path, mug: MugConfig, positions, quats, subset=None, start=None, title=None) -> None:
    """Paper Figs. 11/12: the grasp poses; with ``subset`` the heuristic's picks are highlighted."""
    plt = _plt()
    fig = plt.figure(figsize=(6.5, 6))
    ax = fig.add_subplot(projection="3d")
    draw_mug(ax, mug)
    if subset is None:
        draw_poses(ax, positions, quats)
        pts = positions
    else:
        rest = np.setdiff1d(np.arange(len(positions)), subset)
        ax.scatter(*positions[rest].T, s=3, color="0.6", depthshade=False)
        draw_poses(ax, positions[subset], quats[subset], length=0.03, size=14)
        pts = positions
        if start is not None:
            p0, q0 = start
            draw_poses(ax, p0[None], q0[None], length=0.05, color="k", size=30)
            for i in subset:
                s = np.stack([p0, positions[i]])
                ax.plot(*s.T, color="tab:purple", linewidth=0.6, alpha=0.7)
            pts = np.vstack([positions, p0[None]])
    _equal(ax, pts)
    ax.view_init(elev=15, azim=-80 if subset is None else -60)  # the handle ring seen from its side
    ax.set_title(title or f"{len(positions)} grasp poses: palm centre, normal (red), thumb (green)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def figure_trajectories(path, mug: MugConfig, positions, quats, runs: dict, subsets: dict) -> None:
    """Paper Fig. 13: trajectories for one command set at several c_τ; the grasp poses the heuristic
    picks at the last step are drawn with their orientations."""
    plt = _plt()
    fig = plt.figure(figsize=(10, 9))
    for k, (c, run) in enumerate(runs.items()):
        ax = fig.add_subplot(2, 2, k + 1, projection="3d")
        draw_mug(ax, mug, alpha=0.2)
        ax.scatter(*positions.T, s=1, color="0.7", depthshade=False)
        tr = run["trajectory"]
        ax.plot(tr[:, 0], tr[:, 1], tr[:, 2], color="tab:blue", linewidth=0.8)
        ax.scatter(*tr[0, :3], color="k", s=20)
        ax.scatter(*tr[-1, :3], color="tab:orange", s=20)
        sub = subsets[c]
        draw_poses(ax, positions[sub], quats[sub], length=0.02, size=8)
        _equal(ax, np.vstack([tr[:, :3], positions]))
        steps = run["steps"]
        ax.set_title(f"c_τ = {c:.1f}: " + (f"converged in {steps} steps" if steps is not None
                                            else f"not converged in {len(tr) - 1} steps"), fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def figure_final_pose(path, mug: MugConfig, run: dict, positions, quats, c_tau: float) -> None:
    """Paper Fig. 14: the final palm pose of a converged run, with the hand sketch and the mug."""
    plt = _plt()
    fig = plt.figure(figsize=(6, 6))
    ax = fig.add_subplot(projection="3d")
    draw_mug(ax, mug, alpha=0.35)
    p, q = run["position"], run["quaternion"]
    draw_hand(ax, p, q)
    draw_poses(ax, p[None], q[None], length=0.04, color="k", size=20)
    if run["target"] >= 0:
        draw_poses(ax, positions[run["target"]][None], quats[run["target"]][None], length=0.04,
                   color="tab:blue", size=20)
    _equal(ax, np.array([[-0.08, -0.08, -0.02], [0.12, 0.12, 0.16], p]))
    st = run["steps"]
    ax.set_title(f"final pose, c_τ = {c_tau:.1f}" + (f" ({st} steps)" if st is not None else " (not converged)"))
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def figure_steps(path, summary: list[dict], max_steps: int = 10000) -> None:
    """Steps to convergence against c_τ: medians with IQR per method, beside paper Table I."""
    plt = _plt()
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    pc = sorted(PAPER_TABLE_I)
    axes[0].plot(pc, [PAPER_TABLE_I[c] for c in pc], "ks--", label="paper Table I")
    axes[1].plot(pc, [PAPER_TABLE_I[c] / PAPER_TABLE_I[0.0] for c in pc], "ks--", label="paper Table I")
    cs_all = np.linspace(0, 0.7, 50)
    axes[1].plot(cs_all, 1 / (1 - cs_all), color="0.6", linewidth=1, label="1/(1−c_τ)")
    methods = list(dict.fromkeys(r["method"] for r in summary))
    marks = ["o-", "^-", "s:", "v:", "D-.", "x-."]
    for m, mk in zip(methods, marks * 2):
        s = [r for r in summary if r["method"] == m and np.isfinite(r["median"])]
        if not s:
            continue
        c = np.array([r["c_tau"] for r in s])
        med = np.array([r["median"] for r in s])
        lo = np.array([r["q25"] for r in s])
        hi = np.array([min(r["q75"], max_steps) for r in s])
        axes[0].errorbar(c, med, yerr=[med - lo, hi - med], fmt=mk, capsize=3, label=f"psvf {m} (median, IQR)")
        axes[1].plot(c, [r["ratio"] for r in s], mk, label=f"psvf {m}")
    axes[0].axhline(max_steps, color="r", linewidth=0.8, linestyle=":")
    axes[0].set_xlabel("c_τ")
    axes[0].set_ylabel("steps to convergence")
    axes[1].set_xlabel("c_τ")
    axes[1].set_ylabel("steps(c_τ) / steps(0)")
    for ax in axes:
        ax.set_xlim(-0.05, 1.05)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def all_figures(out: Path, cfg, poses, summary, seed: int = 0, method: str = "greedy",
                c_taus=(0.0, 0.5, 0.7, 1.0)) -> list[Path]:
    """Writes every figure into ``out`` and returns their paths."""
    import psvf

    from .sim import run_one

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    p0, q0 = cfg.sim.start_pose()
    paths = []
    f = out / "grasp_set.png"
    figure_grasp_set(f, cfg.mug, poses.positions, poses.quats)
    paths.append(f)
    first = np.asarray(psvf.fixtures.proximal_subset(poses.positions, p0, cfg.sim.cm_per_unit))
    f = out / "grasp_first_step.png"
    figure_grasp_set(f, cfg.mug, poses.positions, poses.quats, subset=first, start=(p0, q0),
                     title=f"the ⌊d/3⌋ = {len(first)} poses the heuristic picks at the first step")
    paths.append(f)
    runs = {c: run_one(poses, c, seed=seed, method=method, cfg=cfg, record=True) for c in c_taus}
    subsets = {c: np.asarray(psvf.fixtures.proximal_subset(poses.positions, r["trajectory"][-1, :3],
                                                           cfg.sim.cm_per_unit)) for c, r in runs.items()}
    f = out / "grasp_trajectories.png"
    figure_trajectories(f, cfg.mug, poses.positions, poses.quats, runs, subsets)
    paths.append(f)
    f = out / "grasp_final_pose.png"
    figure_final_pose(f, cfg.mug, runs[c_taus[0]], poses.positions, poses.quats, c_taus[0])
    paths.append(f)
    if summary:
        f = out / "grasp_steps.png"
        figure_steps(f, summary, cfg.sim.steps)
        paths.append(f)
    return paths
