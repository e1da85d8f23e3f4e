"""Scenes: a table with one or more objects, each with its grasp targets (``configs/scenes/*.toml``).

A scene gives every object a set of grasp poses (positions (k, 3) m, quaternions (k, 4)
scalar-last, world = WAM base frame) — the goals of the goal posterior and the targets of the
assistance laws — and a success region. Three kinds of grasp targets:

- ``region``: the paper's target region (section III-A), built as the experiment builds it:
  ``count`` boundary points on the sphere of ``radius`` around the grasp pose paired with
  ``count`` boundary orientations at ``angle_deg`` from it; success inside the region.
- ``ring``: ``count`` palm poses around the object's vertical axis at ``standoff``, palm
  normal toward the axis, thumb up, over an arc ``arc_deg`` centred on ``approach_deg``;
  success within ``success_radius`` / ``success_angle_deg`` of any of them.
- ``file``: a pose list in the object's frame (the mug's grasp set), a seeded subset of
  ``count`` poses, moved into the world by the object's position and yaw.

``load(name_or_path)`` reads a shipped scene by name (``single``, ``two_close``,
``three_table``) or a TOML file by path; unknown keys, wrong types and out-of-range values are
errors naming the file and the key.
"""
from __future__ import annotations

import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from ._schema import did_you_mean
from ._resources import shipped_file

__all__ = ["Scene", "SceneObject", "Region", "load", "names", "SceneError"]

_SHIPPED = ("single", "two_close", "three_table")


class SceneError(ValueError):
    """A scene file that cannot be used; the message names the file and the key."""


@dataclass(frozen=True)
class Region:
    """Success region around one pose: within ``radius`` m and ``angle`` rad of (position, quat).
    ``points`` (m, 3) / ``quats`` (m, 4) are its boundary (the paper's fixture targets)."""

    position: np.ndarray
    quat: np.ndarray
    radius: float
    angle: float
    points: np.ndarray
    quats: np.ndarray


@dataclass(frozen=True)
class SceneObject:
    """One object on the table with its grasp poses (world frame)."""

    name: str
    kind: str                       # "cylinder", "box" or "mug"
    position: np.ndarray            # (3,) base centre [m]
    yaw: float                      # rotation about z [rad]
    dims: dict                      # radius/height (cylinder), size (box)
    positions: np.ndarray           # (k, 3) grasp palm positions [m]
    quats: np.ndarray               # (k, 4) grasp palm orientations, x y z w
    grasp_kind: str                 # "region", "ring" or "file"
    region: Region | None = None    # the paper's target region (grasp kind "region")
    success_radius: float = 0.02    # ring/file: success within this of a grasp pose [m] ...
    success_angle: float = np.deg2rad(20.0)  # ... and this total rotation [rad]

    def reached(self, p, q) -> bool:
        """Whether the palm pose (p (3,), q (4,) xyzw) is a success for this object."""
        p, q = np.asarray(p, float), np.asarray(q, float)
        if self.region is not None:
            r = self.region
            return bool(np.linalg.norm(p - r.position) <= r.radius
                        and _angle(q, r.quat[None])[0] <= r.angle)
        d = np.linalg.norm(self.positions - p, axis=1)
        a = _angle(q, self.quats)
        return bool(np.any((d <= self.success_radius) & (a <= self.success_angle)))

    def success_poses(self) -> tuple[np.ndarray, np.ndarray, float, float]:
        """(positions (r, 3), quats (r, 4), radius, angle): success within radius and angle of any pose."""
        if self.region is not None:
            r = self.region
            return r.position[None], r.quat[None], r.radius, r.angle
        return self.positions, self.quats, self.success_radius, self.success_angle


@dataclass(frozen=True)
class Scene:
    name: str
    description: str
    path: Path
    rot_scale: float
    table_center: np.ndarray        # (3,) top-face centre [m]
    table_size: np.ndarray          # (2,) x, y extent [m]
    start_pose: tuple               # (p (3,), q (4,) xyzw)
    objects: list = field(default_factory=list)

    def goals(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """One (positions (k, 3), quats (k, 4)) per object: the form GoalPosterior and the laws take."""
        return [(o.positions, o.quats) for o in self.objects]

    def object_names(self) -> list[str]:
        return [o.name for o in self.objects]

    def reached(self, p, q) -> int:
        """Index of the object whose success region holds the palm pose, or -1."""
        for i, o in enumerate(self.objects):
            if o.reached(p, q):
                return i
        return -1


def names() -> list[str]:
    """Names of the shipped scenes."""
    return list(_SHIPPED)


# ---------------------------------------------------------------- schema

_NUM = (int, float)
_SCHEMA = {
    "scene": {"description": (str, None), "rot_scale": (_NUM, (0.0, None))},
    "table": {"center": ("vec3", None), "size": ("vec2", (0.0, None))},
    "start": {"position": ("vec3", None), "normal": ("vec3", None), "thumb": ("vec3", None)},
}
_OBJECT = {"name": (str, None), "kind": (str, ("cylinder", "box", "mug")), "position": ("vec3", None),
           "yaw_deg": (_NUM, None), "radius": (_NUM, (0.0, None)), "height": (_NUM, (0.0, None)),
           "size": ("vec3", (0.0, None)), "grasps": (dict, None)}
_GRASPS = {
    "region": {"kind": (str, None), "standoff": (_NUM, (0.0, None)), "approach_deg": (_NUM, None),
               "count": (int, (1, None)), "radius": (_NUM, (0.0, None)), "angle_deg": (_NUM, (0.0, 180.0)),
               "seed": (int, (0, None)), "z": (_NUM, None)},
    "ring": {"kind": (str, None), "standoff": (_NUM, (0.0, None)), "approach_deg": (_NUM, None),
             "arc_deg": (_NUM, (0.0, 360.0)), "count": (int, (1, None)), "z": (_NUM, None),
             "success_radius": (_NUM, (0.0, None)), "success_angle_deg": (_NUM, (0.0, 180.0))},
    "file": {"kind": (str, None), "path": (str, None), "count": (int, (1, None)), "seed": (int, (0, None)),
             "success_radius": (_NUM, (0.0, None)), "success_angle_deg": (_NUM, (0.0, 180.0))},
}
_REQUIRED = {"scene": (), "table": ("center", "size"), "start": ("position", "normal", "thumb")}
_OBJECT_REQUIRED = {"cylinder": ("radius", "height"), "box": ("size",), "mug": ()}
_GRASPS_REQUIRED = {"region": ("standoff", "count", "radius", "angle_deg"), "ring": ("standoff", "count"),
                    "file": ("path",)}


class _Checker:
    def __init__(self, path: Path):
        self.path = path

    def fail(self, key: str, msg: str):
        raise SceneError(f"{self.path}: {key}: {msg}")

    def keys(self, table: dict, allowed, where: str, required=()):
        for k in table:
            if k not in allowed:
                self.fail(f"{where}.{k}" if where else k, f"unknown key{did_you_mean(k, allowed)}")
        for k in required:
            if k not in table:
                self.fail(f"{where}.{k}", "missing")

    def value(self, v, spec, key: str):
        kind, rng = spec
        if kind in ("vec2", "vec3"):
            n = int(kind[-1])
            if (not isinstance(v, list) or len(v) != n
                    or not all(isinstance(x, _NUM) and not isinstance(x, bool) for x in v)):
                self.fail(key, f"expected a list of {n} numbers, got {v!r}")
            a = np.asarray(v, float)
            if not np.all(np.isfinite(a)):
                self.fail(key, f"must be finite, got {v!r}")
            if rng is not None and np.any(a <= rng[0]):
                self.fail(key, f"every entry must be > {rng[0]}, got {v!r}")
            return a
        if kind is dict:
            if not isinstance(v, dict):
                self.fail(key, f"expected a table, got {type(v).__name__}")
            return v
        if kind is str:
            if not isinstance(v, str):
                self.fail(key, f"expected a string, got {type(v).__name__}")
            if rng is not None and v not in rng:
                self.fail(key, f"expected one of {', '.join(rng)}, got {v!r}")
            return v
        if isinstance(v, bool) or not isinstance(v, kind):
            want = "an integer" if kind is int else "a number"
            self.fail(key, f"expected {want}, got {v!r}")
        if not np.isfinite(v):
            self.fail(key, f"must be finite, got {v!r}")
        if rng is not None:
            lo, hi = rng
            if kind is int and v < lo:
                self.fail(key, f"must be >= {lo}, got {v}")
            if kind is not int and v <= lo:
                self.fail(key, f"must be > {lo}, got {v}")
            if hi is not None and v > hi:
                self.fail(key, f"must be <= {hi}, got {v}")
        return v

    def table(self, table: dict, schema: dict, where: str, required=()) -> dict:
        self.keys(table, schema, where, required)
        return {k: self.value(v, schema[k], f"{where}.{k}") for k, v in table.items()}


# ---------------------------------------------------------------- construction

def _angle(q, quats) -> np.ndarray:
    """Total rotation angle [rad] between q (4,) and each row of quats (k, 4)."""
    c = np.abs(quats @ (q / np.linalg.norm(q))) / np.linalg.norm(quats, axis=1)
    return 2.0 * np.arccos(np.minimum(c, 1.0))


def _palm_quats(normals, thumb) -> np.ndarray:
    from .grasp.mug import palm_quaternion
    return np.atleast_2d(palm_quaternion(normals, np.broadcast_to(thumb, np.shape(normals))))


def _ring(center_xy, base_z, g: dict) -> tuple[np.ndarray, np.ndarray]:
    k = g["count"]
    arc = np.deg2rad(g.get("arc_deg", 0.0))
    az0 = np.deg2rad(g.get("approach_deg", 180.0))
    az = az0 + (np.linspace(-arc / 2, arc / 2, k) if k > 1 else np.zeros(1))
    radial = np.column_stack([np.cos(az), np.sin(az), np.zeros(k)])
    pos = np.column_stack([center_xy[0] + g["standoff"] * radial[:, 0],
                           center_xy[1] + g["standoff"] * radial[:, 1],
                           np.full(k, base_z + g.get("z", 0.0))])
    return pos, _palm_quats(-radial, [0.0, 0.0, 1.0])


def _object(o: dict, i: int, chk: _Checker) -> SceneObject:
    where = f"objects[{i}]"
    for k in ("name", "kind", "position", "grasps"):
        if k not in o:
            chk.fail(f"{where}.{k}", "missing")
    kind = chk.value(o["kind"], _OBJECT["kind"], f"{where}.kind")
    o = chk.table(o, _OBJECT, where, _OBJECT_REQUIRED[kind])
    pos, yaw = o["position"], np.deg2rad(o.get("yaw_deg", 0.0))
    g = o["grasps"]
    gk = g.get("kind")
    if gk not in _GRASPS:
        chk.fail(f"{where}.grasps.kind", f"expected one of {', '.join(_GRASPS)}, got {gk!r}")
    g = chk.table(g, _GRASPS[gk], f"{where}.grasps", _GRASPS_REQUIRED[gk])
    dims = {k: o[k] for k in ("radius", "height", "size") if k in o}
    if kind == "mug":
        from .grasp.config import MugConfig
        m = MugConfig()
        dims = {"radius": m.body_radius, "height": m.body_height, "handle_x": m.handle_center_x,
                "handle_z": m.handle_center_z, "handle_r": m.handle_major_radius}
    region = None
    extra = {}
    if gk == "region":
        from .experiment.protocol import orientations_at_angle, sphere_surface_points
        az = np.deg2rad(g.get("approach_deg", 180.0))
        radial = np.array([np.cos(az), np.sin(az), 0.0])
        z = g.get("z", dims.get("height", 0.0) / 2)
        centre = pos + g["standoff"] * radial + np.array([0.0, 0.0, z])
        cq = _palm_quats(-radial[None], [0.0, 0.0, 1.0])[0]
        rng = np.random.default_rng(g.get("seed", 0))
        angle = np.deg2rad(g["angle_deg"])
        pts = sphere_surface_points(centre, g["radius"], g["count"], rng)
        qs = orientations_at_angle(cq, angle, g["count"], rng)
        region = Region(centre, cq, float(g["radius"]), float(angle), pts, qs)
        positions, quats = pts, qs
    elif gk == "ring":
        positions, quats = _ring(pos[:2], pos[2], g)
    else:
        from .grasp.io import read_pose_list
        src = Path(g["path"])
        if not src.is_file():
            try:
                src = shipped_file(g["path"])
            except FileNotFoundError as err:
                chk.fail(f"{where}.grasps.path", str(err))
        try:
            lp, lq, _ = read_pose_list(src)
        except (OSError, ValueError) as err:
            chk.fail(f"{where}.grasps.path", f"cannot read the pose list: {err}")
        count = g.get("count", len(lp))
        if count > len(lp):
            chk.fail(f"{where}.grasps.count", f"the pose list has only {len(lp)} poses, got count = {count}")
        idx = np.sort(np.random.default_rng(g.get("seed", 0)).choice(len(lp), count, replace=False))
        rz = Rotation.from_euler("z", yaw)
        positions = pos + rz.apply(lp[idx])
        quats = (rz * Rotation.from_quat(lq[idx])).as_quat()
    if "success_radius" in g:
        extra["success_radius"] = float(g["success_radius"])
    if "success_angle_deg" in g:
        extra["success_angle"] = float(np.deg2rad(g["success_angle_deg"]))
    return SceneObject(o["name"], kind, pos, float(yaw), dims, np.ascontiguousarray(positions, float),
                       np.ascontiguousarray(quats, float), gk, region, **extra)


def _resolve(name_or_path) -> Path:
    if isinstance(name_or_path, Path) or (isinstance(name_or_path, str) and
                                          (name_or_path.endswith(".toml") or "/" in name_or_path)):
        path = Path(name_or_path)
        if not path.is_file():
            raise SceneError(f"{path}: no such scene file")
        return path
    if not isinstance(name_or_path, str):
        raise TypeError(f"name_or_path: expected a scene name or a path, got {type(name_or_path).__name__}")
    if name_or_path not in _SHIPPED:
        raise SceneError(f"scene {name_or_path!r}: not a shipped scene{did_you_mean(name_or_path, _SHIPPED)}; "
                         f"shipped: {', '.join(_SHIPPED)}")
    return shipped_file(f"configs/scenes/{name_or_path}.toml")


def load(name_or_path) -> Scene:
    """The scene of a shipped name (see :func:`names`) or of a TOML file path."""
    path = _resolve(name_or_path)
    chk = _Checker(path)
    try:
        raw = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as err:
        raise SceneError(f"{path}: not valid TOML: {err}") from None
    chk.keys(raw, list(_SCHEMA) + ["objects"], "", ())
    for sec in ("table", "start", "objects"):
        if sec not in raw:
            chk.fail(sec, "missing")
    sec = {s: chk.table(raw.get(s, {}), _SCHEMA[s], s, _REQUIRED[s]) for s in _SCHEMA}
    objs = raw["objects"]
    if not isinstance(objs, list) or not objs:
        chk.fail("objects", "expected at least one [[objects]] table")
    objects = [_object(o if isinstance(o, dict) else chk.fail(f"objects[{i}]", "expected a table"), i, chk)
               for i, o in enumerate(objs)]
    seen = set()
    for i, o in enumerate(objects):
        if o.name in seen:
            chk.fail(f"objects[{i}].name", f"duplicate object name {o.name!r}")
        seen.add(o.name)
    st = sec["start"]
    try:
        q0 = _palm_quats(st["normal"][None], st["thumb"])[0]
    except ValueError as err:
        chk.fail("start.thumb", str(err))
    name = path.stem
    return Scene(name, sec["scene"].get("description", ""), path, float(sec["scene"].get("rot_scale", 0.1)),
                 sec["table"]["center"], sec["table"]["size"], (st["position"], q0), objects)
