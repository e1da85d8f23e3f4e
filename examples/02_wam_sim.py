#!/usr/bin/env python3
"""Simulated Barrett WAM under the palm-twist controller.

Writes two figures:
  docs/img/robot_wam_poses.png          the WAM as a 3-D stick figure of its kinematic chain at a few
                                        poses along a simulated palm-twist motion, with the palm path
  docs/img/robot_wam_step_response.png  palm-velocity step response: commanded vs achieved twist
                                        components over time (500 Hz controller, 1 kHz dynamics)

Run: python examples/02_wam_sim.py [--out DIR]
"""
from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from psvf import robots  # noqa: E402

CONTROL_DT = 0.002  # 500 Hz, the WAM's loop
SIM_SUBSTEPS = 2    # dynamics at 1 kHz


def chain_points(model, q):
    """Origins (k, 3) of every frame of the chain, base first, and the palm pose (4, 4)."""
    pts = np.array([model.fk(q, frame=f)[:3, 3] for f in model.frame_names])
    return pts, model.fk(q)


def simulate(model, q0, twist_of_t, duration):
    """Closed loop from rest at q0; returns times, commanded and achieved palm twists, joint states."""
    sim = robots.ArmSim(model, dt=CONTROL_DT / SIM_SUBSTEPS)
    sim.set_state(q0)
    ctl = robots.CartesianVelocityController(model, dt=CONTROL_DT)
    ctl.reset(q0)
    steps = int(round(duration / CONTROL_DT))
    t = np.arange(1, steps + 1) * CONTROL_DT
    cmd, achieved, qs = np.zeros((steps, 6)), np.zeros((steps, 6)), np.zeros((steps, model.n_joints))
    for k in range(steps):
        cmd[k] = twist_of_t(k * CONTROL_DT)
        tau = ctl.update(cmd[k], sim.q, sim.qd)
        sim.step(tau, n=SIM_SUBSTEPS)
        achieved[k] = model.jacobian(sim.q) @ sim.qd
        qs[k] = sim.q
    return t, cmd, achieved, qs


def plot_poses(model, out: Path) -> None:
    # A palm motion: outward, sideways and up while yawing, then back across while rolling.
    def twist(t):
        if t < 1.2:
            return np.array([0.12, 0.15, 0.10, 0.0, 0.0, 0.4])
        return np.array([-0.05, -0.2, 0.05, 0.5, 0.0, 0.0])

    t, _, _, qs = simulate(model, robots.WAM_READY, twist, 2.4)
    fig = plt.figure(figsize=(7.5, 6.5))
    ax = fig.add_subplot(projection="3d")
    palm_path = np.array([model.fk(q)[:3, 3] for q in qs[::5]])
    ax.plot(*palm_path.T, color="tab:red", lw=1.5, label="palm path (simulated)")
    snapshots = [0, len(qs) // 2, len(qs) - 1]
    colors = plt.cm.viridis(np.linspace(0.0, 0.85, len(snapshots) + 2))
    for c, (label, q) in zip(colors, [("q = 0 (singular)", np.zeros(7)), ("home (folded)", robots.WAM_HOME)]
                             + [(f"t = {t[i]:.2f} s", qs[i]) for i in snapshots]):
        pts, T = chain_points(model, q)
        ax.plot(*pts.T, "-o", color=c, ms=3, lw=2.5, label=label)
        z = T[:3, 2] * 0.12  # palm normal
        ax.quiver(*T[:3, 3], *z, color=c, arrow_length_ratio=0.3, lw=1)
    ax.scatter([0], [0], [-0.346], marker="s", color="k", s=30)
    ax.plot([0, 0], [0, 0], [-0.346, 0], color="k", lw=4)  # column up to the shoulder (base frame)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.set_xlim(-0.3, 0.9)
    ax.set_ylim(-0.6, 0.6)
    ax.set_zlim(-0.35, 1.05)
    ax.set_box_aspect((1.2, 1.2, 1.4))
    ax.view_init(elev=18, azim=-60)
    ax.set_title("Simulated WAM: chain base -> palm at a few poses\n(arrows: palm normal; base frame at the shoulder)")
    ax.legend(loc="upper left", fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    plt.close(fig)


def plot_step_response(model, out: Path) -> None:
    step_at = 0.1
    v = np.array([0.05, -0.04, 0.03, 0.1, -0.15, 0.2])
    t, cmd, achieved, _ = simulate(model, robots.WAM_READY, lambda s: v if s >= step_at else np.zeros(6), 0.7)
    names = ["$v_x$ [m/s]", "$v_y$ [m/s]", "$v_z$ [m/s]", r"$\omega_x$ [rad/s]", r"$\omega_y$ [rad/s]",
             r"$\omega_z$ [rad/s]"]
    fig, axes = plt.subplots(2, 3, figsize=(10, 5.5), sharex=True)
    for i, ax in enumerate(axes.ravel()):
        ax.plot(t, cmd[:, i], "k--", lw=1.2, label="commanded")
        ax.plot(t, achieved[:, i], color="tab:blue", lw=1.5, label="achieved (sim)")
        ax.axvline(step_at + 0.15, color="tab:gray", lw=0.8, ls=":")
        ax.set_ylabel(names[i])
        ax.grid(alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel("time [s]")
    rel = np.linalg.norm(achieved - cmd, axis=1) / np.linalg.norm(v)
    k150 = int(round((step_at + 0.15) / CONTROL_DT)) - 1
    axes[0, 0].legend(fontsize=8)
    fig.suptitle(f"Simulated WAM, palm-twist step at t = {step_at:.1f} s (500 Hz PID, 1 kHz dynamics)\n"
                 f"|error| / |command|: {100 * rel[k150]:.1f} % at +150 ms (dotted line), "
                 f"at most {100 * rel[k150 + 100:].max():.1f} % from +350 ms on")
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", type=Path, default=Path(__file__).resolve().parent.parent / "docs" / "img")
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    wam = robots.load("wam")
    plot_poses(wam, args.out / "robot_wam_poses.png")
    plot_step_response(wam, args.out / "robot_wam_step_response.png")
    print(f"wrote {args.out / 'robot_wam_poses.png'} and {args.out / 'robot_wam_step_response.png'}")


if __name__ == "__main__":
    main()
