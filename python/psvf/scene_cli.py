"""``psvf scene list`` and ``psvf scene show NAME --out fig.png``: the shipped scenes and their figure."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

_COLORS = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown")


def register(subparsers) -> None:
    p = subparsers.add_parser("scene", help="scenes: tables with objects and their grasp targets",
                              description="Lists the shipped scenes or draws one.")
    sub = p.add_subparsers(dest="scene_command", metavar="SUBCOMMAND")
    ls = sub.add_parser("list", help="names of the shipped scenes",
                        description="Prints each shipped scene with its objects and description.")
    ls.set_defaults(func=_list)
    show = sub.add_parser("show", help="draw a scene (3-D view and top view) to a PNG",
                          description="Draws a scene's table, objects, grasp poses (with palm normals), target "
                                      "regions and the palm start pose, in 3-D and from the top, to a PNG.")
    show.add_argument("name", help="shipped scene name (psvf scene list) or path to a scene TOML")
    show.add_argument("--out", required=True, help="output image (PNG)")
    show.add_argument("--debug", action="store_true", help="show the traceback of an error")
    show.set_defaults(func=_show)
    p.set_defaults(func=lambda a: (p.print_help(), 2)[1])


def _list(args) -> int:
    from psvf import scenes
    for n in scenes.names():
        s = scenes.load(n)
        print(f"{n:12s} {len(s.objects)} object(s): {', '.join(s.object_names())} — {s.description}")
    return 0


def _error(msg: str) -> int:
    print(f"psvf: error: {msg}", file=sys.stderr)
    return 2


def _show(args) -> int:
    from psvf import scenes
    try:
        scene = scenes.load(args.name)
    except (ValueError, TypeError, OSError) as err:
        if args.debug:
            raise
        return _error(str(err))
    out = Path(args.out)
    if out.suffix.lower() != ".png":
        return _error(f"--out: expected a .png file, got {args.out!r}")
    if out.parent and not out.parent.exists():
        return _error(f"--out: directory {str(out.parent)!r} does not exist")
    draw_scene(scene, out)
    print(f"figure: {out}")
    return 0


def _outline(o, n: int = 48) -> np.ndarray:
    """Top-view outline (n, 2) of an object."""
    if o.kind == "box":
        sx, sy = o.dims["size"][0] / 2, o.dims["size"][1] / 2
        c = np.array([[-sx, -sy], [sx, -sy], [sx, sy], [-sx, sy], [-sx, -sy]])
    else:
        t = np.linspace(0, 2 * np.pi, n)
        c = o.dims["radius"] * np.column_stack([np.cos(t), np.sin(t)])
    r = np.array([[np.cos(o.yaw), -np.sin(o.yaw)], [np.sin(o.yaw), np.cos(o.yaw)]])
    return o.position[:2] + c @ r.T


def draw_object(ax3, ax2, o, color) -> None:
    """The object's body (outline extruded to its height) in 3-D and its outline from the top."""
    ring = _outline(o)
    h = o.dims["size"][2] if o.kind == "box" else o.dims["height"]
    z0 = o.position[2]
    for z in (z0, z0 + h):
        ax3.plot(ring[:, 0], ring[:, 1], np.full(len(ring), z), color=color, lw=1)
    for k in range(0, len(ring), max(1, len(ring) // 8)):
        ax3.plot([ring[k, 0]] * 2, [ring[k, 1]] * 2, [z0, z0 + h], color=color, lw=0.6)
    ax2.fill(ring[:, 0], ring[:, 1], color=color, alpha=0.3)
    ax2.annotate(o.name, o.position[:2], ha="center", va="center", fontsize=8)


def draw_grasps(ax3, ax2, o, color, arrow: float = 0.03) -> None:
    """Grasp palm positions and palm normals (arrows of length ``arrow`` m)."""
    from scipy.spatial.transform import Rotation
    n = Rotation.from_quat(o.quats).as_matrix()[:, :, 2]
    p = o.positions
    ax3.scatter(p[:, 0], p[:, 1], p[:, 2], s=6, color=color)
    ax3.quiver(p[:, 0], p[:, 1], p[:, 2], n[:, 0], n[:, 1], n[:, 2], length=arrow, color=color, lw=0.5)
    ax2.scatter(p[:, 0], p[:, 1], s=6, color=color, label=f"{o.name}: {len(p)} grasp poses ({o.grasp_kind})")
    if o.region is not None:
        t = np.linspace(0, 2 * np.pi, 64)
        c = o.region.position[:2] + o.region.radius * np.column_stack([np.cos(t), np.sin(t)])
        ax2.plot(c[:, 0], c[:, 1], ls="--", color=color, lw=0.8)


def draw_start(ax3, ax2, scene, arrow: float = 0.06) -> None:
    from scipy.spatial.transform import Rotation
    p, q = scene.start_pose
    n = Rotation.from_quat(q).as_matrix()[:, 2]
    ax3.scatter(*p, color="k", marker="s")
    ax3.quiver(*p, *n, length=arrow, color="k")
    ax2.scatter(p[0], p[1], color="k", marker="s", label="palm start")


def draw_table(ax3, ax2, scene) -> None:
    c, s = scene.table_center, scene.table_size
    x = c[0] + s[0] / 2 * np.array([-1, 1, 1, -1, -1])
    y = c[1] + s[1] / 2 * np.array([-1, -1, 1, 1, -1])
    ax3.plot(x, y, np.full(5, c[2]), color="0.5")
    ax2.plot(x, y, color="0.5", lw=0.8)


def draw_scene(scene, out: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(11, 5))
    ax3 = fig.add_subplot(1, 2, 1, projection="3d")
    ax2 = fig.add_subplot(1, 2, 2)
    draw_table(ax3, ax2, scene)
    for i, o in enumerate(scene.objects):
        color = _COLORS[i % len(_COLORS)]
        draw_object(ax3, ax2, o, color)
        draw_grasps(ax3, ax2, o, color)
    draw_start(ax3, ax2, scene)
    ax3.set_xlabel("x [m]")
    ax3.set_ylabel("y [m]")
    ax3.set_zlabel("z [m]")
    lims = np.array([ax3.get_xlim(), ax3.get_ylim(), ax3.get_zlim()])
    ax3.set_box_aspect(lims[:, 1] - lims[:, 0])
    ax3.set_title(f"scene {scene.name}")
    ax2.set_aspect("equal")
    ax2.set_xlabel("x [m]")
    ax2.set_ylabel("y [m]")
    ax2.set_title("top view (dashed: target region)")
    ax2.legend(fontsize=7, loc="upper left")
    fig.suptitle(scene.description)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)
