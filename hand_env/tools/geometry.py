"""Envelope radius: the smallest circle enclosing a tool's cross-section in its grasp plane.

The grasp plane is the tool frame's y-z plane (x = 0). The cross-section is computed from the
compiled geometry of the geoms named ``tool/grip*``: a box contributes the points where its 12
edges pierce the plane (the corners of its section polygon), a cylinder or capsule the points
where 64 lines of its side surface do (an exact sample of its section ellipse). The smallest
enclosing circle of those points is found with Welzl's algorithm.
"""

from __future__ import annotations

import itertools

import mujoco
import numpy as np

__all__ = [
    "GRIP_PREFIX",
    "cross_section_points",
    "envelope_radius",
    "smallest_enclosing_circle",
]

GRIP_PREFIX = "tool/grip"
"""Geoms whose name starts with this form the grasped part (its cross-section is the
envelope)."""

_SIDE_LINES = 64
_EDGES = [
    (a, b)
    for a, b in itertools.combinations(itertools.product((-1.0, 1.0), repeat=3), 2)
    if sum(x != y for x, y in zip(a, b, strict=True)) == 1
]
_BOX_EDGE_START = np.array([a for a, _ in _EDGES])  # (12, 3) unit-box edge endpoints
_BOX_EDGE_END = np.array([b for _, b in _EDGES])
_PHI = np.linspace(0.0, 2.0 * np.pi, _SIDE_LINES, endpoint=False)
_RING = np.stack([np.cos(_PHI), np.sin(_PHI), np.zeros_like(_PHI)], axis=1)  # (64, 3)
_BOX = int(mujoco.mjtGeom.mjGEOM_BOX)
_ROUND = (int(mujoco.mjtGeom.mjGEOM_CYLINDER), int(mujoco.mjtGeom.mjGEOM_CAPSULE))
_GRIP = GRIP_PREFIX.encode()


def _plane_hits(p0: np.ndarray, p1: np.ndarray) -> np.ndarray:
    """Points where the segments p0[i]-p1[i] cross x = 0, as (k, 2) y-z coordinates."""
    x0, x1 = p0[:, 0], p1[:, 0]
    crosses = (x0 * x1 <= 0) & (x0 != x1)
    t = x0[crosses] / (x0[crosses] - x1[crosses])
    pts = p0[crosses] + t[:, None] * (p1[crosses] - p0[crosses])
    return pts[:, 1:]


def _is_grip(model: mujoco.MjModel, geom: int) -> bool:
    start = int(model.name_geomadr[geom])
    return bytes(model.names[start : start + len(_GRIP)]) == _GRIP


def cross_section_points(model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    """(k, 2) boundary points (y, z) of the grip geoms' section by the plane x = 0 (world
    frame of a tool-only model, which is the tool frame)."""
    chunks = []
    for g in range(model.ngeom):
        if not _is_grip(model, g):
            continue
        centre = data.geom_xpos[g]
        rot = data.geom_xmat[g].reshape(3, 3)
        size = model.geom_size[g]
        gtype = int(model.geom_type[g])
        if gtype == _BOX:
            start = centre + (_BOX_EDGE_START * size) @ rot.T
            end = centre + (_BOX_EDGE_END * size) @ rot.T
        elif gtype in _ROUND:
            ring = _RING * size[0]
            axis = rot[:, 2] * size[1]
            ring = centre + ring @ rot.T
            start, end = ring - axis, ring + axis
        else:
            name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g)
            raise ValueError(f"grip geom {name!r} has unsupported type {gtype}")
        chunks.append(_plane_hits(start, end))
    if not chunks or sum(len(c) for c in chunks) == 0:
        raise ValueError("the tool's grip geoms do not cross its grasp plane (x = 0)")
    return np.concatenate(chunks)


def _circle_two(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, float]:
    centre = (a + b) / 2.0
    return centre, float(np.linalg.norm(a - centre))


def _circle_three(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> tuple[np.ndarray, float]:
    ab, ac = b - a, c - a
    d = 2.0 * (ab[0] * ac[1] - ab[1] * ac[0])
    if abs(d) < 1e-18:  # collinear: the two farthest points span the circle
        pairs = [(a, b), (a, c), (b, c)]
        return max((_circle_two(p, q) for p, q in pairs), key=lambda cr: cr[1])
    ux = (ac[1] * (ab @ ab) - ab[1] * (ac @ ac)) / d
    uy = (ab[0] * (ac @ ac) - ac[0] * (ab @ ab)) / d
    centre = a + np.array([ux, uy])
    return centre, float(np.hypot(ux, uy))


def smallest_enclosing_circle(points: np.ndarray, seed: int = 0) -> tuple[np.ndarray, float]:
    """Centre and radius of the smallest circle enclosing (k, 2) points (Welzl, expected
    linear time; the shuffle is seeded so the result is reproducible)."""
    pts = np.asarray(points, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) == 0:
        raise ValueError(f"expected a non-empty (k, 2) array of points, got shape {pts.shape}")
    pts = pts[np.random.default_rng(seed).permutation(len(pts))]
    eps = 1e-12
    centre, radius = pts[0].copy(), 0.0
    for i in range(1, len(pts)):
        if np.linalg.norm(pts[i] - centre) <= radius + eps:
            continue
        centre, radius = pts[i].copy(), 0.0
        for j in range(i):
            if np.linalg.norm(pts[j] - centre) <= radius + eps:
                continue
            centre, radius = _circle_two(pts[i], pts[j])
            for k in range(j):
                if np.linalg.norm(pts[k] - centre) > radius + eps:
                    centre, radius = _circle_three(pts[i], pts[j], pts[k])
    return centre, radius


def envelope_radius(model: mujoco.MjModel, data: mujoco.MjData) -> float:
    """Radius (m) of the smallest circle enclosing the grip's section in the grasp plane."""
    return smallest_enclosing_circle(cross_section_points(model, data))[1]
