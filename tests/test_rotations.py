"""plant.geometry's rotation vector -> matrix (Rodrigues), held to its closed-form
properties and to scipy's Rotation, which the modal analysis used before."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from plant.geometry import rotvec_to_matrix


@pytest.mark.parametrize("angle", [0.0, 1e-9, 1e-6, 1e-4, 1e-2, 0.5, 2.0, np.pi - 1e-3])
def test_rodrigues_is_a_rotation_about_the_vector_by_its_length(angle):
    rng = np.random.default_rng(7)
    for _ in range(20):
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        R = rotvec_to_matrix(angle * axis)
        np.testing.assert_allclose(R @ R.T, np.eye(3), rtol=0, atol=4e-15)
        assert np.linalg.det(R) == pytest.approx(1.0, abs=4e-15)
        np.testing.assert_allclose(R @ axis, axis, rtol=0, atol=4e-15)  # the axis stays put
        # a unit vector normal to the axis turns by the angle
        n = np.cross(axis, [1.0, 0.0, 0.0])
        n /= np.linalg.norm(n)
        assert float(n @ R @ n) == pytest.approx(np.cos(angle), abs=4e-15)
        want = Rotation.from_rotvec(angle * axis).as_matrix()
        np.testing.assert_allclose(R, want, rtol=0, atol=4e-15)
