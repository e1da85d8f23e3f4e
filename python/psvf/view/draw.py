"""The drawing: one function per thing drawn, each fed by decoded psvf_lcm messages.

Every function takes a :class:`Canvas` (the viser scene and GUI with the handles it has made) and the
messages it draws; it creates its scene nodes on first use and afterwards only moves or recolours
them. Nothing here reads the bus or a log: see :mod:`psvf.view.sources`.

Scene nodes (names are the contract of the browser tests and of docs/view.md):
``/wam/<link>`` and ``/denso/<link>`` (robots), ``/palm`` (palm frame), ``/targets/points`` and
``/targets/orientations`` (the trial's boundary points and orientations), ``/fixture/delta_star``
(δ* as arrows from the palm), ``/commands/phi`` and ``/commands/v`` (φ and v).
"""
from __future__ import annotations

import math

import numpy as np
from scipy.spatial.transform import Rotation

from .geometry import RobotGeometry

GREY = (160, 160, 160)
WAM_COLOR = (90, 110, 140)
DENSO_COLOR = (230, 160, 40)
CYLINDER_COLOR = (200, 40, 40)
TARGET_COLOR = (20, 170, 90)
FIXTURE_COLOR = (40, 120, 255)          # picked translational columns of δ*
FIXTURE_IDLE_COLOR = (150, 190, 255)    # columns not picked
FIXTURE_ROT_COLOR = (150, 60, 220)      # rotational columns, drawn as rotation vectors
PHI_COLOR = (255, 140, 0)               # φ, the user's command
V_COLOR = (0, 190, 60)                  # v, the command sent

#: Arrow length per unit of twist: m per (m/s) for φ and v, m per rad for rotational δ* columns.
TWIST_ARROW_S = 1.5
ROT_ARROW_M = 0.1


def wxyz(q_xyzw) -> tuple:
    q = np.asarray(q_xyzw, dtype=float)
    return (float(q[3]), float(q[0]), float(q[1]), float(q[2]))


def pose_pq(T: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return T[:3, 3].copy(), Rotation.from_matrix(T[:3, :3]).as_quat()


class Canvas:
    """The viser server's scene and GUI plus the handles made so far; greys everything when stale."""

    def __init__(self, server):
        self.server = server
        self.scene = server.scene
        self.gui = server.gui
        self.nodes: dict[str, object] = {}
        self.stale = False
        self._colored: dict[str, tuple[str, object]] = {}   # name -> (attribute, true colour)
        self._placed: dict[str, tuple] = {}

    def node(self, name: str, make):
        """The handle called ``name``, made by ``make()`` the first time."""
        h = self.nodes.get(name)
        if h is None:
            h = self.nodes[name] = make()
        return h

    def remove(self, name: str) -> None:
        h = self.nodes.pop(name, None)
        if h is not None:
            h.remove()
        self._colored.pop(name, None)
        self._placed.pop(name, None)

    def place(self, name: str, position, quat_xyzw) -> None:
        """Moves node ``name``; sends nothing when the pose has not changed."""
        key = (tuple(np.round(position, 6)), tuple(np.round(quat_xyzw, 6)))
        if self._placed.get(name) == key:
            return
        self._placed[name] = key
        h = self.nodes[name]
        h.position = tuple(float(x) for x in position)
        h.wxyz = wxyz(quat_xyzw)

    def color(self, name: str, value, attr: str = "color") -> None:
        """Gives node ``name`` its colour (grey while stale); sends nothing when unchanged."""
        if attr == "colors":
            value = np.asarray(value, np.uint8)
        prev = self._colored.get(name)
        self._colored[name] = (attr, value)
        if prev is None and not self.stale:
            return          # made with this colour
        if prev is None or not _same(prev[1], value):
            self._apply_color(name)

    def _apply_color(self, name: str) -> None:
        attr, value = self._colored[name]
        if self.stale:
            value = np.broadcast_to(np.array(GREY, np.uint8), np.shape(value)).copy() if attr == "colors" else GREY
        setattr(self.nodes[name], attr, value)

    def set_stale(self, stale: bool) -> None:
        if stale != self.stale:
            self.stale = stale
            for name in self._colored:
                self._apply_color(name)


def _same(a, b) -> bool:
    return np.shape(a) == np.shape(b) and np.array_equal(np.asarray(a), np.asarray(b))


def _make_visuals(canvas: Canvas, prefix: str, geom: RobotGeometry, color) -> None:
    for frame in geom.frames:
        canvas.node(f"{prefix}/{frame}", lambda f=frame: canvas.scene.add_frame(f"{prefix}/{f}", show_axes=False))
        for i, v in enumerate(geom.visuals[frame]):
            name = f"{prefix}/{frame}/v{i}"
            kw = dict(position=tuple(v.position), wxyz=wxyz(v.quat), cast_shadow=False, receive_shadow=False)
            if v.kind == "box":
                make = lambda n=name, v=v, kw=kw: canvas.scene.add_box(n, color=color, dimensions=v.size, **kw)
            elif v.kind == "cylinder":
                make = lambda n=name, v=v, kw=kw: canvas.scene.add_cylinder(n, radius=v.size[0], height=v.size[1],
                                                                            color=color, **kw)
            else:
                make = lambda n=name, v=v, kw=kw: canvas.scene.add_icosphere(n, radius=v.size[0], color=color,
                                                                             subdivisions=2, **kw)
            canvas.node(name, make)
            canvas.color(name, color)


def draw_robot(canvas: Canvas, prefix: str, geom: RobotGeometry, q, base_position=(0, 0, 0),
               base_quat=(0, 0, 0, 1), color=WAM_COLOR) -> None:
    """A robot at joint positions q (n,) rad, its base at (position (3,) m, quat xyzw) in the world."""
    if f"{prefix}/{geom.frames[0]}" not in canvas.nodes:
        canvas.node(prefix, lambda: canvas.scene.add_frame(prefix, show_axes=False))
        _make_visuals(canvas, prefix, geom, color)
    canvas.place(prefix, base_position, base_quat)
    for frame, T in geom.link_poses(q).items():
        canvas.place(f"{prefix}/{frame}", *pose_pq(T))


def draw_wam(canvas: Canvas, geom: RobotGeometry, state) -> None:
    """The WAM and its Barrett Hand from a joint_state_t (WAM_STATE); the WAM base is the world frame."""
    q = np.asarray(state.position, dtype=float)
    if q.shape == (geom.n_joints,) and np.all(np.isfinite(q)):
        draw_robot(canvas, "/wam", geom, q, color=WAM_COLOR)


def positioner_base(geom: RobotGeometry, state, target_pose, default) -> tuple[np.ndarray, np.ndarray]:
    """Where the DENSO base is in the world: the logged target pose (TARGET_POSE) composed with the inverse
    of the DENSO's own FK (DENSO_STATE), so the drawing agrees with what the bus says; ``default``
    (position, quat) when either message is missing."""
    if state is None or target_pose is None:
        return default
    q = np.asarray(state.position, float)
    T_tip = geom.model.fk(q)
    T_world = np.eye(4)
    T_world[:3, :3] = Rotation.from_quat(target_pose.orientation).as_matrix()
    T_world[:3, 3] = target_pose.position
    return pose_pq(T_world @ np.linalg.inv(T_tip))


def draw_positioner(canvas: Canvas, geom: RobotGeometry, state, base) -> None:
    """The DENSO and the cylinder it holds from a joint_state_t (DENSO_STATE), base (position, quat)."""
    q = np.asarray(state.position, dtype=float)
    if q.shape != (geom.n_joints,) or not np.all(np.isfinite(q)):
        return
    draw_robot(canvas, "/denso", geom, q, base[0], base[1], color=DENSO_COLOR)
    for i in range(len(geom.visuals[geom.frames[-1]])):
        canvas.color(f"/denso/{geom.frames[-1]}/v{i}", CYLINDER_COLOR)


def draw_palm(canvas: Canvas, pose) -> None:
    """The palm frame (axes) from a pose_t (WAM_PALM)."""
    canvas.node("/palm", lambda: canvas.scene.add_frame("/palm", axes_length=0.08, axes_radius=0.004))
    canvas.place("/palm", pose.position, pose.orientation)


def draw_targets(canvas: Canvas, target_set) -> None:
    """The trial's boundary points (spheres) and orientations (axes at the points' centroid) from a
    target_set_t (PSVF_TARGET_SET)."""
    pts = np.asarray(target_set.points, float).reshape(-1, 3)
    quats = np.asarray(target_set.orientations, float).reshape(-1, 4)
    key = (target_set.trial_id, pts.tobytes(), quats.tobytes())
    if canvas.nodes.get("/targets/points") is not None and getattr(canvas, "_target_key", None) == key:
        return
    canvas._target_key = key
    canvas.remove("/targets/points")
    canvas.remove("/targets/orientations")
    if len(pts):
        canvas.node("/targets/points", lambda: canvas.scene.add_point_cloud(
            "/targets/points", points=pts.astype(np.float32), colors=TARGET_COLOR, point_size=0.015,
            point_shape="circle"))
        canvas.color("/targets/points", TARGET_COLOR, attr="colors")
    if len(quats):
        center = pts.mean(axis=0) if len(pts) else np.zeros(3)
        wxyzs = np.array([wxyz(q) for q in quats], np.float32)
        canvas.node("/targets/orientations", lambda: canvas.scene.add_batched_axes(
            "/targets/orientations", batched_wxyzs=wxyzs, batched_positions=np.tile(center, (len(quats), 1)).astype(np.float32),
            axes_length=0.06, axes_radius=0.003))


def _arrows(canvas: Canvas, name: str, points: np.ndarray, colors: np.ndarray, radius: float) -> None:
    """Node ``name`` showing len(points) arrows (points (N, 2, 3), colours (N, 3)); remade when N changes."""
    h = canvas.nodes.get(name)
    if h is not None and h.points.shape != points.shape:
        canvas.remove(name)
        h = None
    if h is None:
        canvas.node(name, lambda: canvas.scene.add_arrows(name, points=points, colors=colors, shaft_radius=radius,
                                                          head_radius=2.5 * radius, head_length=6 * radius))
    else:
        h.points = points
    canvas.color(name, colors, attr="colors")


def draw_fixture(canvas: Canvas, fixture, palm_position) -> None:
    """δ* from a fixture_vectors_t (PSVF_FIXTURE) as arrows from the palm: translational columns to
    their boundary points (picked ones brighter), rotational columns as rotation vectors scaled by
    ROT_ARROW_M."""
    m = int(fixture.m)
    ds = np.asarray(fixture.delta_star, float).reshape(6, m) if m else np.zeros((6, 0))
    p = np.asarray(palm_position, float)
    picked = set(int(i) for i in fixture.picked)
    starts, ends, colors = [], [], []
    for j in range(m):
        lin, rot = ds[:3, j], ds[3:, j]
        if np.linalg.norm(lin) >= np.linalg.norm(rot):
            ends.append(p + lin)
            colors.append(FIXTURE_COLOR if j in picked else FIXTURE_IDLE_COLOR)
        else:
            ends.append(p + ROT_ARROW_M * rot)
            colors.append(FIXTURE_ROT_COLOR)
        starts.append(p)
    if not starts:
        canvas.remove("/fixture/delta_star")
        return
    pts = np.stack([np.array(starts), np.array(ends)], axis=1).astype(np.float32)
    _arrows(canvas, "/fixture/delta_star", pts, np.array(colors, np.uint8), 0.003)


def draw_commands(canvas: Canvas, twist, palm_position) -> None:
    """φ (the user's command) and v (the command sent) from a twist_cmd_t (PSVF_TWIST): their linear
    parts as two arrows from the palm, TWIST_ARROW_S long per m/s."""
    p = np.asarray(palm_position, float)
    for name, vec, col in (("/commands/phi", twist.phi, PHI_COLOR), ("/commands/v", twist.v, V_COLOR)):
        lin = np.asarray(vec, float)[:3] * TWIST_ARROW_S
        if not np.all(np.isfinite(lin)):
            continue
        pts = np.array([[p, p + lin]], np.float32)
        _arrows(canvas, name, pts, np.array([col], np.uint8), 0.006)
        canvas.nodes[name].visible = bool(np.linalg.norm(lin) > 1e-4)


def trial_markdown(trial, target_set, twist, now_utime: int | None, timeout: float | None) -> str:
    """The trial panel: trial number, c_τ, method, time (left), success, from trial_event_t (PSVF_TRIAL),
    target_set_t and twist_cmd_t."""
    lines = []
    tid = trial.trial_id if trial is not None else (target_set.trial_id if target_set is not None else None)
    lines.append(f"**trial** {tid if tid is not None else '–'}")
    c_tau = trial.c_tau if trial is not None else (target_set.c_tau if target_set is not None else None)
    if c_tau is not None:
        c = np.asarray(c_tau, float)
        lines.append(f"**c_τ** {c[0]:.2f}" if np.allclose(c, c[0]) else "**c_τ** " + " ".join(f"{x:.2f}" for x in c))
    method = trial.method if trial is not None else (target_set.method if target_set is not None else None)
    if method is not None:
        lines.append(f"**method** {'cone' if method == 1 else 'greedy'}")
    if trial is not None:
        if trial.event == 2:   # END
            lines.append(f"**{'success' if trial.success else 'no success'}** after {trial.duration:.1f} s")
        elif now_utime is not None:
            elapsed = max(0.0, (now_utime - trial.utime) * 1e-6)
            timeout = trial.duration if trial.duration > 0 else timeout   # START: the trial's timeout
            if timeout:
                lines.append(f"**time left** {max(0.0, timeout - elapsed):.1f} s")
            else:
                lines.append(f"**time** {elapsed:.1f} s")
    if twist is not None and twist.status != 0:
        lines.append(f"filter status {twist.status}")
    return "  \n".join(lines)


def draw_trial(canvas: Canvas, handle, trial, target_set, twist, now_utime, timeout) -> None:
    """Writes the trial panel into the markdown ``handle``."""
    text = trial_markdown(trial, target_set, twist, now_utime, timeout)
    if handle.content != text:
        handle.content = text


def draw_rates(canvas: Canvas, handle, rates: dict[str, float], view_hz: float) -> None:
    """Message rates per channel (Hz) and the view's own update rate into the markdown ``handle``."""
    rows = [f"| {ch} | {hz:.0f} |" for ch, hz in sorted(rates.items())]
    text = "| channel | Hz |\n|---|---|\n" + "\n".join(rows) + f"\n\nview updates: {view_hz:.0f} Hz"
    if handle.content != text:
        handle.content = text


def draw_banner(canvas: Canvas, handle, silence: float, stale: bool) -> None:
    """The "no data" banner (markdown ``handle``) and the grey scene while the bus is silent."""
    canvas.set_stale(stale)
    text = (f"### ⚠ no data\nnothing on the bus for {silence:.1f} s" if math.isfinite(silence)
            else "### ⚠ no data\nnothing received yet") if stale else ""
    if handle.content != text:
        handle.content = text
    handle.visible = stale


#: Colours of goals 0, 1, 2, ... (cycled): the goal points in the scene and their posterior bars.
GOAL_COLORS = [(230, 60, 60), (40, 140, 230), (250, 180, 20), (150, 80, 200), (20, 170, 150), (240, 110, 180)]


def goal_color(g: int) -> tuple:
    return GOAL_COLORS[g % len(GOAL_COLORS)]


def draw_goals(canvas: Canvas, target_set) -> None:
    """The scene's goals (grasp palm positions, one colour per goal) from a target_set_t with a law."""
    n = int(getattr(target_set, "num_goals", 0) or 0)
    sizes = list(target_set.goal_sizes) if n else []
    key = (target_set.trial_id, n, tuple(sizes), np.asarray(target_set.goal_positions, float).tobytes() if n else b"")
    if getattr(canvas, "_goals_key", None) == key:
        return
    canvas._goals_key = key
    canvas.remove("/targets/goals")
    if not n:
        return
    pts = np.asarray(target_set.goal_positions, float).reshape(-1, 3)
    colors = np.concatenate([np.tile(goal_color(g), (k, 1)) for g, k in enumerate(sizes)]).astype(np.uint8)
    canvas.node("/targets/goals", lambda: canvas.scene.add_point_cloud(
        "/targets/goals", points=pts.astype(np.float32), colors=colors, point_size=0.012, point_shape="circle"))
    canvas.color("/targets/goals", colors, attr="colors")


def intent_markdown(intent) -> str:
    """The law panel: the law, the α or c_τ it used, the goal it acts on, the most likely goal."""
    lines = [f"**law** {intent.law or '–'}"]
    if intent.alpha >= 0:
        lines.append(f"**α** {intent.alpha:.2f}")
    if intent.c_tau >= 0:
        lines.append(f"**c_τ** {intent.c_tau:.2f}")
    if intent.num_goals:
        lines.append(f"**most likely** goal {intent.most_likely} ({intent.confidence:.0%})")
    if intent.goal >= 0:
        lines.append(f"**acting on** goal {intent.goal}")
    return "  \n".join(lines)


def draw_intent(canvas: Canvas, panel: dict, intent) -> None:
    """The goal posterior as one bar per goal and the law panel, from an intent_t (PSVF_INTENT).
    ``panel`` holds the GUI handles: "folder", "law" (markdown), "labels" and "bars" (lists, grown here)."""
    gui = canvas.gui
    if "folder" not in panel:
        panel["folder"] = gui.add_folder("assistance")
        with panel["folder"]:
            panel["law"] = gui.add_markdown("")
        panel["labels"], panel["bars"] = [], []
    text = intent_markdown(intent)
    if panel["law"].content != text:
        panel["law"].content = text
    post = np.asarray(intent.posterior, float)
    while len(panel["bars"]) < len(post):
        g = len(panel["bars"])
        with panel["folder"]:
            panel["labels"].append(gui.add_markdown(""))
            panel["bars"].append(gui.add_progress_bar(0.0, color=goal_color(g)))
    for g, (label, bar) in enumerate(zip(panel["labels"], panel["bars"])):
        shown = g < len(post)
        label.visible = bar.visible = shown
        if shown:
            p = float(post[g]) if np.isfinite(post[g]) else 0.0
            t = f"goal {g}: {p:.2f}" + (" ◀" if g == intent.most_likely else "")
            if label.content != t:
                label.content = t
            bar.value = round(100.0 * min(1.0, max(0.0, p)), 1)
