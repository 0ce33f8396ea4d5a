"""Unit meshes for the scene's instanced nodes (viser batched meshes): a sphere and a
box. One batched node draws every hook, laser dot and ghost mark (or both trolleys) and
moves them all with one message a frame, where a node each cost one message each
(issue 32: the scene's cost per crane is its messages)."""

from __future__ import annotations

import numpy as np

RINGS, SEGMENTS = 8, 14  # a sphere of radius 0.1 m looks round at the scene's distances


def unit_sphere() -> tuple[np.ndarray, np.ndarray]:
    """Vertices and faces of a radius-1 latitude-longitude sphere (poles included)."""
    theta = np.linspace(0.0, np.pi, RINGS + 1)[1:-1]  # the rings between the poles
    phi = np.linspace(0.0, 2 * np.pi, SEGMENTS, endpoint=False)
    t, p = np.meshgrid(theta, phi, indexing="ij")
    ring = np.stack([np.sin(t) * np.cos(p), np.sin(t) * np.sin(p), np.cos(t)], -1)
    verts = np.vstack([[0.0, 0.0, 1.0], ring.reshape(-1, 3), [0.0, 0.0, -1.0]])
    south = len(verts) - 1

    def v(r: int, s: int) -> int:  # ring r, segment s (wrapping)
        return 1 + r * SEGMENTS + s % SEGMENTS

    faces = []
    for s in range(SEGMENTS):  # outward (counter-clockwise seen from outside)
        faces.append([0, v(0, s), v(0, s + 1)])
        for r in range(RINGS - 2):
            faces += [[v(r, s), v(r + 1, s), v(r + 1, s + 1)],
                      [v(r, s), v(r + 1, s + 1), v(r, s + 1)]]  # fmt: skip
        faces.append([south, v(RINGS - 2, s + 1), v(RINGS - 2, s)])
    return verts.astype(np.float32), np.array(faces, dtype=np.uint32)


def box(dims: tuple[float, float, float]) -> tuple[np.ndarray, np.ndarray]:
    """Vertices and faces of a box of these dimensions centred on the origin."""
    hx, hy, hz = (0.5 * d for d in dims)
    signs = (-1, 1)
    verts = np.array([[sx * hx, sy * hy, sz * hz] for sx in signs for sy in signs for sz in signs],
                     np.float32)  # fmt: skip
    # vertex i = 4 * (x > 0) + 2 * (y > 0) + (z > 0); two triangles per side, outward
    quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    faces = [[a, b, c] for a, b, c, _ in quads] + [[a, c, d] for a, _, c, d in quads]
    return verts, np.array(faces, dtype=np.uint32)
