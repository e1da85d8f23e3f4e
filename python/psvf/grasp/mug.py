"""Mug geometry as a signed distance function (SDF), and the palm frame convention.

The mug is the union of a solid cylinder (the body; radius ``body_radius``,
from z = 0 to ``body_height``) and a torus (the handle; its ring lies in the
x–z plane around ``(handle_center_x, 0, handle_center_z)``).  The cup's opening
is not modelled: the body is solid.

Palm frame: z is the palm normal (the approach direction, pointing out of the
palm toward the object), x is the thumb direction (the Barrett Hand's finger 3
side), y = z × x.  Quaternions are scalar-last (x, y, z, w).
"""
from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from .config import MugConfig


def palm_quaternion(normal, thumb) -> np.ndarray:
    """Quaternion (x, y, z, w) of the palm frame with z = ``normal`` and x = ``thumb``.

    ``thumb`` is made orthogonal to ``normal`` first; both are (3,) or (N, 3).
    """
    n = np.asarray(normal, float)
    t = np.asarray(thumb, float)
    single = n.ndim == 1
    n, t = np.atleast_2d(n), np.atleast_2d(t)
    n = n / np.linalg.norm(n, axis=1, keepdims=True)
    t = t - np.sum(t * n, axis=1, keepdims=True) * n
    norm_t = np.linalg.norm(t, axis=1, keepdims=True)
    if np.any(norm_t < 1e-9):
        raise ValueError("thumb: must not be parallel to the palm normal")
    t = t / norm_t
    y = np.cross(n, t)
    mats = np.stack([t, y, n], axis=2)  # columns x, y, z
    q = Rotation.from_matrix(mats).as_quat()
    return q[0] if single else q


def palm_axes(quats) -> tuple[np.ndarray, np.ndarray]:
    """Palm normal (palm z) and thumb direction (palm x) of quaternions (N, 4) or (4,)."""
    m = Rotation.from_quat(np.asarray(quats, float)).as_matrix()
    return m[..., :, 2], m[..., :, 0]


class Mug:
    """Signed distance, normals and surface sampling of a :class:`MugConfig` mug."""

    def __init__(self, cfg: MugConfig | None = None):
        self.cfg = cfg or MugConfig()
        c = self.cfg
        if min(c.body_radius, c.body_height, c.handle_major_radius, c.handle_minor_radius) <= 0:
            raise ValueError(f"mug: dimensions must be positive, got {c}")
        if c.handle_minor_radius >= c.handle_major_radius:
            raise ValueError("mug: handle_minor_radius must be smaller than handle_major_radius")

    # -- signed distance ------------------------------------------------------------------
    def body_sdf(self, x: np.ndarray) -> np.ndarray:
        """Signed distance (m) of points (..., 3) to the body cylinder (negative inside)."""
        c = self.cfg
        x = np.asarray(x, float)
        d_r = np.hypot(x[..., 0], x[..., 1]) - c.body_radius
        d_z = np.abs(x[..., 2] - 0.5 * c.body_height) - 0.5 * c.body_height
        outside = np.hypot(np.maximum(d_r, 0.0), np.maximum(d_z, 0.0))
        return outside + np.minimum(np.maximum(d_r, d_z), 0.0)

    def handle_sdf(self, x: np.ndarray) -> np.ndarray:
        """Signed distance (m) of points (..., 3) to the handle torus (negative inside)."""
        c = self.cfg
        x = np.asarray(x, float)
        ring = np.hypot(x[..., 0] - c.handle_center_x, x[..., 2] - c.handle_center_z) - c.handle_major_radius
        return np.hypot(ring, x[..., 1]) - c.handle_minor_radius

    def sdf(self, x: np.ndarray) -> np.ndarray:
        """Signed distance (m) of points (..., 3) to the mug (negative inside)."""
        return np.minimum(self.body_sdf(x), self.handle_sdf(x))

    def normal(self, x: np.ndarray, eps: float = 1e-6) -> np.ndarray:
        """Outward unit normals (..., 3): the SDF gradient by central differences."""
        x = np.asarray(x, float)
        g = np.empty(x.shape)
        for k in range(3):
            e = np.zeros(3)
            e[k] = eps
            g[..., k] = (self.sdf(x + e) - self.sdf(x - e)) / (2 * eps)
        return g / np.linalg.norm(g, axis=-1, keepdims=True)

    # -- surface samples ------------------------------------------------------------------
    def sample_body(self, count: int, rng: np.random.Generator, margin: float) -> tuple[np.ndarray, np.ndarray]:
        """Points (count, 3) uniform on the body's side (``margin`` from both edges) and their normals."""
        c = self.cfg
        phi = rng.uniform(0.0, 2 * np.pi, count)
        z = rng.uniform(margin, c.body_height - margin, count)
        nrm = np.stack([np.cos(phi), np.sin(phi), np.zeros(count)], axis=1)
        pts = nrm * c.body_radius + np.stack([np.zeros(count), np.zeros(count), z], axis=1)
        return pts, nrm

    def sample_top(self, count: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        """Points (count, 3) uniform on the top cap and their normals (+z)."""
        c = self.cfg
        r = c.body_radius * np.sqrt(rng.uniform(0.0, 1.0, count))
        phi = rng.uniform(0.0, 2 * np.pi, count)
        pts = np.stack([r * np.cos(phi), r * np.sin(phi), np.full(count, c.body_height)], axis=1)
        nrm = np.tile([0.0, 0.0, 1.0], (count, 1))
        return pts, nrm

    def sample_handle(self, count: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        """Points (count, 3) on the handle torus outside the body, and their normals."""
        c = self.cfg
        pts_all, nrm_all = [], []
        have = 0
        while have < count:
            theta = rng.uniform(0.0, 2 * np.pi, 2 * count)
            psi = rng.uniform(0.0, 2 * np.pi, 2 * count)
            radial = np.stack([np.cos(theta), np.zeros_like(theta), np.sin(theta)], axis=1)
            nrm = np.cos(psi)[:, None] * radial + np.sin(psi)[:, None] * np.array([0.0, 1.0, 0.0])
            centre = np.array([c.handle_center_x, 0.0, c.handle_center_z])
            pts = centre + c.handle_major_radius * radial + c.handle_minor_radius * nrm
            keep = self.body_sdf(pts) > 1e-9
            pts_all.append(pts[keep])
            nrm_all.append(nrm[keep])
            have += int(keep.sum())
        return np.concatenate(pts_all)[:count], np.concatenate(nrm_all)[:count]
