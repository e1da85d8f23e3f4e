"""``psvf demo``: the cube-target fixture demo (paper Figs. 2 and 5), headless.

A cube-shaped translational target, the fixture vectors δ* from the current position to its
vertices, and the output of the Positive-Span Virtual Fixture for one input command at
c_τ ∈ {1, 0.5, 0} (green, yellow, red, as in the paper). A second panel shows the robot inside the
target, where the vertex vectors span the space and the command passes unchanged (Fig. 2, right).
"""
from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

C_TAUS = (1.0, 0.5, 0.0)
COLORS = {1.0: "tab:green", 0.5: "gold", 0.0: "tab:red"}
# cube target: centre (m) and half edge (m); start positions outside and inside it; the input
CUBE_CENTER = np.array([0.5, 0.0, 0.2])
CUBE_HALF = 0.1
P_OUTSIDE = np.array([0.0, -0.25, 0.0])
P_INSIDE = np.array([0.53, 0.04, 0.17])
PHI = np.array([0.35, 0.45, -0.15, 0.0, 0.0, 0.0])   # twist (m/s, rad/s): partly toward the cube


def default_output() -> Path:
    """01_cube_fixture.png in the working directory (never inside the installed package or the
    source tree; examples/01_cube_fixture.py writes the README's copy in docs/img/)."""
    return Path.cwd() / "01_cube_fixture.png"


def compute(p: np.ndarray, method: str = "greedy") -> dict:
    """Fixture vectors (6, 8) from position p and the filtered outputs {c_τ: v (6,)}."""
    import psvf
    from psvf import fixtures

    delta_star = fixtures.toward_points(fixtures.cube_vertices(CUBE_CENTER, CUBE_HALF), p)
    outputs = {}
    for c in C_TAUS:
        f = psvf.PositiveSpanFixture(6, c, method, capacity=delta_star.shape[1])
        outputs[c] = f.filter(PHI, delta_star)
    return {"delta_star": delta_star, "outputs": outputs,
            "picked": psvf.pos_vectors(delta_star, PHI)}


def _cube_edges(ax, center, half):
    v = center + half * np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    for i in range(8):
        for j in range(i + 1, 8):
            if np.isclose(np.abs(v[i] - v[j]).sum(), 2 * half):   # the 12 edges
                ax.plot(*zip(v[i], v[j]), color="0.4", lw=1)


def run_cube_demo(out: Path | str | None = None, method: str = "greedy") -> Path:
    """Writes the figure (PNG) and returns its path. Uses the Agg backend (no display needed)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out) if out is not None else default_output()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig = plt.figure(figsize=(12, 5.5))
    panels = [(P_OUTSIDE, "outside the target (Figs. 2 left, 5)"),
              (P_INSIDE, "inside the target (Fig. 2 right)")]
    for k, (p, title) in enumerate(panels):
        res = compute(p, method)
        ax = fig.add_subplot(1, 2, k + 1, projection="3d")
        _cube_edges(ax, CUBE_CENTER, CUBE_HALF)
        d = res["delta_star"][:3]
        for j in range(d.shape[1]):
            style = dict(color="tab:blue", lw=1.6 if j in res["picked"] else 0.8,
                         alpha=1.0 if j in res["picked"] else 0.45)
            ax.quiver(*p, *d[:, j], arrow_length_ratio=0.06, **style)
        # arrows drawn to a common length scale per panel; the widths decrease so that
        # coinciding outputs stay visible
        scale = 0.6 * max(np.linalg.norm(CUBE_CENTER - p), 1.5 * CUBE_HALF) / np.linalg.norm(PHI[:3])
        ax.quiver(*p, *(scale * PHI[:3]), color="k", lw=5, arrow_length_ratio=0.1, label="input φ")
        for (c, v), lw in zip(res["outputs"].items(), (3.5, 2.3, 1.3)):
            ax.quiver(*p, *(scale * v[:3]), color=COLORS[c], lw=lw, arrow_length_ratio=0.1,
                      label=f"output, c_τ = {c:g}")
        pts = np.vstack([p, p + d.T, p + scale * PHI[:3]] + [p + scale * v[:3] for v in res["outputs"].values()])
        mid, half = (pts.max(0) + pts.min(0)) / 2, (pts.max(0) - pts.min(0)).max() / 2 * 1.05
        ax.set_xlim(mid[0] - half, mid[0] + half)
        ax.set_ylim(mid[1] - half, mid[1] + half)
        ax.set_zlim(mid[2] - half, mid[2] + half)
        ax.set_box_aspect((1, 1, 1))
        ax.scatter(*p, color="k", s=20)
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.set_zlabel("z (m)")
        ax.set_title(f"{title}\nmethod = {method}; blue: δ* to the vertices (bold: picked)", fontsize=9)
        ax.view_init(elev=22, azim=-60)
        if k == 0:
            ax.legend(loc="upper left", fontsize=8)
    fig.suptitle("Positive-Span Virtual Fixture toward a cube target")
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def _print_summary(method: str) -> None:
    for name, p in (("outside", P_OUTSIDE), ("inside", P_INSIDE)):
        res = compute(p, method)
        print(f"{name}: picked columns {res['picked']}")
        for c, v in res["outputs"].items():
            print(f"  c_tau = {c:<3g} v = {np.array2string(v[:3], precision=3)} m/s")


def _run(args: argparse.Namespace) -> int:
    _print_summary(args.method)
    path = run_cube_demo(args.out, args.method)
    print(f"wrote {path}")
    return 0


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", type=Path, default=None,
                        help="PNG to write (default: ./01_cube_fixture.png)")
    parser.add_argument("--method", choices=("greedy", "cone"), default="greedy",
                        help="positive-span projection (default: greedy, as in the paper)")


def register(subparsers) -> None:
    """Adds ``psvf demo`` to the ``psvf`` parser."""
    p = subparsers.add_parser("demo", help="cube-target fixture demo: writes a 3-D figure (PNG)",
                              description="The cube-target fixture demo (paper Figs. 2 and 5): "
                                          "writes a 3-D figure, headless.")
    add_arguments(p)
    p.set_defaults(func=_run)
