"""Visual geometry of the shipped robots, read from the ``<visual>`` elements of their URDFs (boxes,
cylinders, spheres), and the pose of every link from the robot's KDL model (:mod:`psvf.robots`)."""
from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from psvf import robots


@dataclass(frozen=True)
class Visual:
    """One visual shape of a link, in the link frame."""

    kind: str                 # "box", "cylinder" (axis z) or "sphere"
    size: tuple               # box (x, y, z); cylinder (radius, length); sphere (radius,), m
    position: np.ndarray      # (3,) m
    quat: np.ndarray          # (4,) x, y, z, w


def _origin(el) -> tuple[np.ndarray, np.ndarray]:
    o = el.find("origin")
    xyz = np.zeros(3) if o is None else np.array([float(x) for x in o.get("xyz", "0 0 0").split()])
    rpy = np.zeros(3) if o is None else np.array([float(x) for x in o.get("rpy", "0 0 0").split()])
    return xyz, Rotation.from_euler("xyz", rpy).as_quat()   # URDF rpy: R = Rz(y) Ry(p) Rx(r)


def read_visuals(urdf: str | Path) -> dict[str, list[Visual]]:
    """link name -> its visual shapes (meshes are skipped: the shipped URDFs have none)."""
    root = ET.parse(str(urdf)).getroot()
    out: dict[str, list[Visual]] = {}
    for link in root.iter("link"):
        shapes = []
        for vis in link.findall("visual"):
            geom = vis.find("geometry")
            if geom is None or len(geom) == 0:
                continue
            g = geom[0]
            if g.tag == "box":
                size = tuple(float(x) for x in g.get("size").split())
            elif g.tag == "cylinder":
                size = (float(g.get("radius")), float(g.get("length")))
            elif g.tag == "sphere":
                size = (float(g.get("radius")),)
            else:
                continue
            p, q = _origin(vis)
            shapes.append(Visual(g.tag, size, p, q))
        out[link.get("name")] = shapes
    return out


class RobotGeometry:
    """A shipped robot for drawing: its model, the frames of its chain and their visuals."""

    def __init__(self, name: str):
        self.name = name
        self.model = robots.load(name)
        self.frames = list(self.model.frame_names)
        visuals = read_visuals(robots.urdf_path(name))
        self.visuals = {f: visuals.get(f, []) for f in self.frames}

    @property
    def n_joints(self) -> int:
        return self.model.n_joints

    def link_poses(self, q) -> dict[str, np.ndarray]:
        """frame -> (4, 4) pose in the robot's base frame for joint positions q (n,) rad."""
        q = np.asarray(q, dtype=float)
        return {f: self.model.fk(q, frame=f) for f in self.frames}
