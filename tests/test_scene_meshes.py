"""The scene's instanced meshes (app/viser/scene_meshes.py): closed, outward-facing, and
the size their closed forms give."""

from __future__ import annotations

import numpy as np
import pytest

from app.viser.scene_meshes import box, unit_sphere


def _normals_and_centres(verts: np.ndarray, faces: np.ndarray):
    tri = verts[faces].astype(float)
    return np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), tri.mean(axis=1)


@pytest.mark.parametrize("mesh", [unit_sphere(), box((0.4, 0.35, 0.2))], ids=["sphere", "box"])
def test_every_face_points_outward_and_every_edge_is_shared_once(mesh):
    verts, faces = mesh
    n, c = _normals_and_centres(verts, faces)
    assert np.all(np.einsum("ij,ij->i", n, c) > 0)  # both centred on the origin
    # a closed surface: each directed edge once, and its reverse once (from the neighbour)
    edges = [(int(f[i]), int(f[(i + 1) % 3])) for f in faces for i in range(3)]
    assert len(set(edges)) == len(edges)
    assert {(b, a) for a, b in edges} == set(edges)


def test_the_sizes_match_their_closed_forms():
    verts, faces = box((0.4, 0.35, 0.2))
    n, _ = _normals_and_centres(verts, faces)
    assert 0.5 * np.linalg.norm(n, axis=1).sum() == pytest.approx(
        2 * (0.4 * 0.35 + 0.35 * 0.2 + 0.4 * 0.2), rel=1e-6
    )
    verts, faces = unit_sphere()
    assert np.allclose(np.linalg.norm(verts, axis=1), 1.0, atol=1e-6)  # on the sphere
    n, _ = _normals_and_centres(verts, faces)
    # an inscribed polyhedron: less area than the sphere's 4 pi, within 5 % at this size
    area = 0.5 * np.linalg.norm(n, axis=1).sum()
    assert 0.95 * 4 * np.pi < area < 4 * np.pi
