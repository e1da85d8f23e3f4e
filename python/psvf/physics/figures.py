"""Figures of the physics grasp check: poses coloured by outcome (like paper Fig. 11) and closed hands."""
from __future__ import annotations

import numpy as np

from ..grasp.figures import _equal, _plt, draw_mug, draw_poses

#: Colour of each outcome.
OUTCOME_COLORS = {"held": "tab:green", "drop": "tab:red", "collision": "0.45"}


def draw_cylinder(ax, radius: float, height: float, alpha: float = 0.25, color: str = "tab:brown") -> None:
    """The experiment's cylinder (centre at the origin, axis z), m."""
    th = np.linspace(0, 2 * np.pi, 40)
    T, Z = np.meshgrid(th, np.linspace(-height / 2, height / 2, 2))
    ax.plot_surface(radius * np.cos(T), radius * np.sin(T), Z, color=color, alpha=alpha, linewidth=0)


def _draw_object(ax, obj: str, cfg, mug) -> None:
    if obj == "mug":
        draw_mug(ax, mug)
    else:
        draw_cylinder(ax, cfg.cylinder.radius, cfg.cylinder.height)


def figure_outcomes(path, obj: str, cfg, mug, positions, quats, outcomes, title: str | None = None) -> None:
    """The palm poses (centre, normal, thumb as in Fig. 11), the centres coloured by outcome."""
    plt = _plt()
    fig = plt.figure(figsize=(7, 6))
    ax = fig.add_subplot(projection="3d")
    _draw_object(ax, obj, cfg, mug)
    outcomes = np.asarray(outcomes)
    for name, color in OUTCOME_COLORS.items():
        sel = outcomes == name
        if np.any(sel):
            draw_poses(ax, positions[sel], quats[sel], color=color, normal_color="0.7", thumb_color="0.85", size=10)
            ax.scatter([], [], [], color=color, label=f"{name} ({int(sel.sum())})")
    _equal(ax, positions)
    ax.view_init(elev=15, azim=-80)
    ax.legend(loc="upper left")
    ax.set_title(title or f"physics grasp check: {len(positions)} palm poses, {obj}")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def draw_closed_hand(ax, segments, palm_position, palm_quat, palm_radius: float, color="k") -> None:
    """The palm disc and the three fingers (knuckle → proximal → distal → tip) as lines."""
    from scipy.spatial.transform import Rotation
    R = Rotation.from_quat(palm_quat).as_matrix()
    th = np.linspace(0, 2 * np.pi, 30)
    disc = palm_position + palm_radius * (np.cos(th)[:, None] * R[:, 0] + np.sin(th)[:, None] * R[:, 1])
    ax.plot(*disc.T, color=color, linewidth=1.0)
    for f, c in zip(segments, ("tab:blue", "tab:cyan", "tab:purple")):
        ax.plot(*f.T, color=c, linewidth=2.5, marker="o", markersize=2)


def figure_closed_hands(path, checker, cases: list[tuple[str, np.ndarray, np.ndarray]], mug,
                        view: tuple[float, float] = (20, -60)) -> None:
    """One panel per (title, palm position, palm quaternion): the hand closed on the object (after
    closing, before gravity), the object drawn at its pose then."""
    from scipy.spatial.transform import Rotation
    plt = _plt()
    n = len(cases)
    cols = min(3, n)
    rows = -(-n // cols)
    fig = plt.figure(figsize=(4.2 * cols, 4.0 * rows))
    cfg = checker.cfg
    for k, (title, p, q) in enumerate(cases):
        ax = fig.add_subplot(rows, cols, k + 1, projection="3d")
        checker.close(p, q)
        op, oq = checker.object_pose()
        # draw the hand in the object's frame so the object stays where the figure draws it
        Ro = Rotation.from_quat(oq)
        seg = Ro.inv().apply((checker.finger_segments() - op).reshape(-1, 3)).reshape(3, 4, 3)
        pp = Ro.inv().apply(p - op)
        pq = (Ro.inv() * Rotation.from_quat(q)).as_quat()
        _draw_object(ax, checker.object, cfg, mug)
        draw_closed_hand(ax, seg, pp, pq, cfg.hand.palm_radius)
        _equal(ax, np.vstack([seg.reshape(-1, 3), pp[None], [[0, 0, 0]]]))
        ax.view_init(elev=view[0], azim=view[1])
        ax.set_title(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def cylinder_cases(standoff_axis: float, radius: float) -> list[tuple[str, np.ndarray, np.ndarray]]:
    """The closed cases of the tests on the experiment's cylinder (palm on its −y side facing +y)."""
    from ..grasp.mug import palm_quaternion
    side = palm_quaternion([0.0, 1.0, 0.0], [1.0, 0.0, 0.0])
    rot = palm_quaternion([0.0, 1.0, 0.0], [0.0, 0.0, 1.0])
    return [(f"side, palm {standoff_axis * 100:.0f} cm from the axis", np.array([0.0, -standoff_axis, 0.0]), side),
            (f"side, {radius * 100 + 2:.1f} cm from the axis", np.array([0.0, -(radius + 0.02), 0.0]), side),
            ("side, 5 cm farther out", np.array([0.0, -(standoff_axis + 0.05), 0.0]), side),
            ("thumb along the axis, palm 5 cm above the middle", np.array([0.0, -standoff_axis, 0.05]), rot)]


def figure_cylinder_cases(path, checker, standoff_axis: float = 0.10) -> None:
    """The hand closed on the experiment's cylinder in the tests' closed cases, each titled with its outcome."""
    cases = []
    for title, p, q in cylinder_cases(standoff_axis, checker.cfg.cylinder.radius):
        cases.append((f"{title}: {checker.check(p, q).outcome}", p, q))
    figure_closed_hands(path, checker, cases, None, view=(25, -35))
