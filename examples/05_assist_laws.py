"""The assistance laws on the two_close scene (docs/assist.md).

Writes three figures to ``--out`` (default docs/img):
  assist_c_tau.png      psvf_goal's confidence → c_τ mapping (defaults and two variants)
  assist_posterior.png  the goal posterior and the c_τ / α used during one noisy approach
  assist_paths.png      palm paths of the same noisy user under every law (top view)
Run: ``.venv/bin/python examples/05_assist_laws.py [--out DIR]``.
"""
import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from scipy.spatial.transform import Rotation  # noqa: E402

from psvf import assist, scenes  # noqa: E402
from psvf.sim import RUNNING, ScenePipeline  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
M = np.diag([0.2, 0.2, 0.2, 0.8, 0.8, 0.8])   # full input → 0.2 m/s, 0.8 rad/s (the experiment's speeds)


def noisy_user(target_p, target_q, seed, noise=0.5):
    rng = np.random.default_rng(seed)

    def u(p, q):
        e = np.concatenate([target_p - p, (Rotation.from_quat(target_q) * Rotation.from_quat(q).inv()).as_rotvec()])
        return np.clip(np.linalg.solve(M, 2.0 * e) + rng.normal(0, noise, 6), -1, 1)
    return u


def run(scene, name, intended=1, seed=3, timeout=8.0):
    law = assist.make_law(name, goals=scene.goals())
    pipe = ScenePipeline(M)
    pipe.begin_trial(scene, law, timeout)
    user = noisy_user(scene.objects[intended].positions[20], scene.objects[intended].quats[20], seed)
    rows = []
    while True:
        rows.append((pipe.time, *pipe.position, *law.posterior.probs, pipe.c_tau, pipe.alpha))
        if pipe.step(user(pipe.position, pipe.quat)) != RUNNING:
            break
    rows.append((pipe.time, *pipe.position, *law.posterior.probs, pipe.c_tau, pipe.alpha))
    return np.array(rows), pipe.reached, pipe.time


def fig_c_tau(out: Path) -> Path:
    conf = np.linspace(0, 1, 401)
    fig, ax = plt.subplots(figsize=(5.5, 3.6))
    for label, p in (("defaults: c_max 1, c_min 0.2, conf 0.5…0.95", {}),
                     ("c_min 0.5", {"c_min": 0.5}),
                     ("conf_lo 0.7, conf_hi 0.9", {"conf_lo": 0.7, "conf_hi": 0.9})):
        ax.plot(conf, [assist.confidence_c_tau(c, p) for c in conf], label=label)
    ax.axvspan(0, 0.5, color="0.92")
    ax.text(0.25, 0.1, "below 1/G\n(G = 2) never", ha="center", fontsize=8)
    ax.set_xlabel("confidence max_g P(g)")
    ax.set_ylabel("c_τ of psvf_goal")
    ax.set_ylim(0, 1.05)
    ax.legend(fontsize=7, loc="lower left")
    ax.set_title("psvf_goal: c_τ falls as the confidence rises")
    fig.tight_layout()
    path = out / "assist_c_tau.png"
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def fig_posterior(scene, out: Path) -> Path:
    rows, reached, t = run(scene, "psvf_goal")
    blend, _, _ = run(scene, "blend")
    fig, axs = plt.subplots(1, 2, figsize=(10, 3.6))
    for g, o in enumerate(scene.objects):
        axs[0].plot(rows[:, 0], rows[:, 4 + g], label=f"P({o.name})" + (" (intended)" if g == 1 else ""))
    axs[0].plot(rows[:, 0], rows[:, 6], "k--", label="c_τ used by psvf_goal")
    axs[0].set_xlabel("time [s]")
    axs[0].set_title(f"psvf_goal: reached {scene.objects[reached].name if reached >= 0 else 'nothing'} in {t:.2f} s")
    axs[0].legend(fontsize=8)
    axs[1].plot(blend[:, 0], blend[:, 5], label="P(right)")
    axs[1].plot(blend[:, 0], blend[:, 7], "k--", label="α used by blend")
    axs[1].set_xlabel("time [s]")
    axs[1].set_title("blend: α follows the confidence")
    axs[1].legend(fontsize=8)
    fig.tight_layout()
    path = out / "assist_posterior.png"
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def fig_paths(scene, out: Path) -> Path:
    fig, ax = plt.subplots(figsize=(6.5, 5))
    for o in scene.objects:
        ax.scatter(o.positions[:, 0], o.positions[:, 1], s=5, color="0.6")
        ax.add_patch(plt.Circle(o.position[:2], o.dims["radius"], color="0.85"))
        ax.annotate(o.name, o.position[:2], ha="center", va="center", fontsize=8)
    for name in assist.LAW_NAMES:
        rows, reached, t = run(scene, name)
        res = f"{scene.objects[reached].name} in {t:.2f} s" if reached >= 0 else "timeout"
        ax.plot(rows[:, 1], rows[:, 2], lw=1, label=f"{name}: {res}")
    p0, _ = scene.start_pose
    ax.scatter(p0[0], p0[1], color="k", marker="s", label="start")
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title("two_close: one noisy user (same noise) aiming at 'right'")
    ax.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    path = out / "assist_paths.png"
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "docs" / "img"), help="output directory (default: docs/img)")
    out = Path(ap.parse_args().out)
    out.mkdir(parents=True, exist_ok=True)
    scene = scenes.load("two_close")
    for path in (fig_c_tau(out), fig_posterior(scene, out), fig_paths(scene, out)):
        print("wrote", path)


if __name__ == "__main__":
    main()
