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

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from . import _schema as sc
from ._schema import did_you_mean
from ._resources import shipped_file

__all__ = ["Scene", "SceneObject", "Region", "load", "names", "SceneError"]

_SHIPPED = ("single", "two_close", "three_table")


class SceneError(sc.ConfigError):
    """A scene file that cannot be used; the message names the file, the key and (where known) its
    line. A ValueError (psvf._schema.ConfigError)."""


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

def _vec(n: int, positive: bool = False) -> sc.List:
    return sc.List(sc.Float(0.0, min_open=True) if positive else sc.Float(), length=n)


_POSITIVE = sc.Float(0.0, min_open=True)
_ANGLE = sc.Float(0.0, 180.0, min_open=True)
_SUCCESS = {"success_radius": _POSITIVE, "success_angle_deg": _ANGLE}
_GRASPS = {
    "region": sc.Table({"kind": sc.Str(), "standoff": _POSITIVE, "approach_deg": sc.Float(), "count": sc.Int(1),
                        "radius": _POSITIVE, "angle_deg": _ANGLE, "seed": sc.Int(0), "z": sc.Float()},
                       required=("standoff", "count", "radius", "angle_deg")),
    "ring": sc.Table({"kind": sc.Str(), "standoff": _POSITIVE, "approach_deg": sc.Float(),
                      "arc_deg": sc.Float(0.0, 360.0, min_open=True), "count": sc.Int(1), "z": sc.Float(), **_SUCCESS},
                     required=("standoff", "count")),
    "file": sc.Table({"kind": sc.Str(), "path": sc.Str(nonempty=True), "count": sc.Int(1), "seed": sc.Int(0),
                      **_SUCCESS}, required=("path",)),
}
_OBJECT_FIELDS = {"name": sc.Str(nonempty=True), "kind": sc.Str(choices=("cylinder", "box", "mug")),
                  "position": _vec(3), "yaw_deg": sc.Float(), "radius": _POSITIVE, "height": _POSITIVE,
                  "size": _vec(3, positive=True), "grasps": sc.Anything()}
_OBJECT_REQUIRED = {"cylinder": ("radius", "height"), "box": ("size",), "mug": ()}


class _ByKind(sc.Spec):
    """A table whose ``kind`` key picks the table spec (and so the keys allowed and required)."""

    def __init__(self, specs: dict, kind_spec: sc.Str):
        self.specs, self.kind_spec = specs, kind_spec

    def describe(self):
        return "a table"

    def validate(self, value, key):
        only_kind = {k: v for k, v in value.items() if k == "kind"} if isinstance(value, dict) else value
        sc.Table({"kind": self.kind_spec}, required=("kind",)).validate(only_kind, key)
        return self.specs[value["kind"]].validate(value, key)


_GRASPS_SPEC = _ByKind(_GRASPS, sc.Str(choices=tuple(_GRASPS)))
_OBJECT_SPEC = _ByKind({k: sc.Table({**_OBJECT_FIELDS, "grasps": _GRASPS_SPEC},
                                    required=("name", "kind", "position", "grasps") + r)
                        for k, r in _OBJECT_REQUIRED.items()}, _OBJECT_FIELDS["kind"])
_SCHEMA = sc.Table({
    "scene": sc.Table({"description": sc.Str(), "rot_scale": _POSITIVE}),
    "table": sc.Table({"center": _vec(3), "size": _vec(2, positive=True)}, required=("center", "size")),
    "start": sc.Table({"position": _vec(3), "normal": _vec(3), "thumb": _vec(3)},
                      required=("position", "normal", "thumb")),
    "objects": sc.List(_OBJECT_SPEC, min_len=1),
}, required=("table", "start", "objects"))


class _Checker:
    """Errors found after the schema check (duplicate names, unusable grasp files): SceneError
    naming the file and the key."""

    def __init__(self, path: Path):
        self.path = path

    def fail(self, key: str, msg: str):
        raise SceneError(msg, str(self.path), key)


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
    kind = o["kind"]
    pos, yaw = np.asarray(o["position"], float), np.deg2rad(o.get("yaw_deg", 0.0))
    g = o["grasps"]
    gk = g["kind"]
    dims = {k: (np.asarray(o[k], float) if k == "size" else o[k]) for k in ("radius", "height", "size") if k in o}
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
        raw = sc.load_toml(path, _SCHEMA)
    except sc.ConfigError as err:
        raise SceneError(err.problem, err.file, err.key, err.line) from None
    sec = {"scene": raw.get("scene", {}), "table": raw["table"], "start": raw["start"]}
    objects = [_object(o, i, chk) for i, o in enumerate(raw["objects"])]
    seen = set()
    for i, o in enumerate(objects):
        if o.name in seen:
            chk.fail(f"objects[{i}].name", f"duplicate object name {o.name!r}")
        seen.add(o.name)
    st = sec["start"]
    try:
        q0 = _palm_quats(np.asarray(st["normal"], float)[None], np.asarray(st["thumb"], float))[0]
    except ValueError as err:
        chk.fail("start.thumb", str(err))
    name = path.stem
    return Scene(name, sec["scene"].get("description", ""), path, float(sec["scene"].get("rot_scale", 0.1)),
                 np.asarray(sec["table"]["center"], float), np.asarray(sec["table"]["size"], float),
                 (np.asarray(st["position"], float), q0), objects)
