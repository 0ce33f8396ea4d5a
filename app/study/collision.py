"""3D contact tests of payload plate, hooks and cables against box obstacles.

Separating-axis test for triangle vs box (Akenine-Moller 2001: the box's 3 face
normals, the triangle normal, and the 9 edge cross products), slab test for segment
vs box, closest-point distance for sphere vs box.
"""

from __future__ import annotations

import numpy as np

from app.study.course import Box


def _bounds(b: Box) -> tuple[np.ndarray, np.ndarray]:
    lo = np.array([b.x0, b.y0, b.z0])
    hi = np.array([b.x1, b.y1, b.z1])
    return (lo + hi) / 2, (hi - lo) / 2


def triangle_hits_box(tri: np.ndarray, b: Box) -> bool:
    """True if the filled triangle (3x3) touches or overlaps the box."""
    c, h = _bounds(b)
    v = np.asarray(tri, float) - c
    edges = [v[1] - v[0], v[2] - v[1], v[0] - v[2]]
    axes = [np.eye(3)[i] for i in range(3)]
    axes.append(np.cross(edges[0], edges[1]))
    axes += [np.cross(np.eye(3)[i], e) for i in range(3) for e in edges]
    for a in axes:
        if np.dot(a, a) < 1e-18:
            continue  # degenerate axis (parallel edges): no information
        p = v @ a
        r = np.dot(h, np.abs(a))
        if p.min() > r or p.max() < -r:
            return False
    return True


def segment_hits_box(p0: np.ndarray, p1: np.ndarray, b: Box) -> bool:
    """True if the segment p0-p1 touches the box (slab method)."""
    lo = np.array([b.x0, b.y0, b.z0])
    hi = np.array([b.x1, b.y1, b.z1])
    d = np.asarray(p1, float) - np.asarray(p0, float)
    t0, t1 = 0.0, 1.0
    for i in range(3):
        if abs(d[i]) < 1e-15:
            if p0[i] < lo[i] or p0[i] > hi[i]:
                return False
            continue
        a, c = (lo[i] - p0[i]) / d[i], (hi[i] - p0[i]) / d[i]
        t0, t1 = max(t0, min(a, c)), min(t1, max(a, c))
        if t0 > t1:
            return False
    return True


def sphere_hits_box(center: np.ndarray, radius: float, b: Box) -> bool:
    lo = np.array([b.x0, b.y0, b.z0])
    hi = np.array([b.x1, b.y1, b.z1])
    q = np.clip(center, lo, hi)
    return float(np.sum((np.asarray(center) - q) ** 2)) <= radius * radius


def crane_hits_box(
    plate: list[np.ndarray],
    hooks: list[np.ndarray],
    tops: list[np.ndarray],
    b: Box,
    hook_radius: float = 0.06,
) -> bool:
    """Plate triangles (fan of the outline), hook spheres, cable segments vs one box."""
    # everything lies inside the bounding box of its points (hooks grown by their
    # radius): away from the box, which is nearly always, the exact tests are skipped
    pts = np.array([*plate, *hooks, *tops], float)
    lo = np.array([b.x0, b.y0, b.z0]) - hook_radius
    hi = np.array([b.x1, b.y1, b.z1]) + hook_radius
    if np.any(pts.max(axis=0) < lo) or np.any(pts.min(axis=0) > hi):
        return False
    if len(plate) >= 3:
        for k in range(1, len(plate) - 1):
            if triangle_hits_box(np.array([plate[0], plate[k], plate[k + 1]]), b):
                return True
    if any(sphere_hits_box(h, hook_radius, b) for h in hooks):
        return True
    return any(segment_hits_box(t, h, b) for t, h in zip(tops, hooks))
