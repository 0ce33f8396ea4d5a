"""plant/eigen.py against scipy.linalg (an independent implementation) and the defining
identities: K V = M V diag(w), V^T M V = I, a N = 0 with N orthonormal."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sl

from plant.eigen import eigh_general, null_space


@pytest.mark.parametrize("seed", range(6))
def test_the_generalized_eigenproblem_matches_scipy_and_its_definition(seed):
    rng = np.random.default_rng(seed)
    n = 4
    a = rng.standard_normal((n, n))
    m = a @ a.T + n * np.eye(n)  # positive definite
    b = rng.standard_normal((n, n))
    k = b + b.T
    w, v = eigh_general(k, m)
    w_ref, v_ref = sl.eigh(k, m)
    assert np.allclose(w, w_ref, rtol=1e-12, atol=1e-12)
    assert np.allclose(k @ v, m @ v @ np.diag(w), atol=1e-11)
    assert np.allclose(v.T @ m @ v, np.eye(n), atol=1e-12)
    # the same vectors up to sign, and ours signed: largest entry positive
    assert np.allclose(np.abs(np.sum(v * (m @ v_ref), axis=0)), 1.0, atol=1e-10)
    big = v[np.argmax(np.abs(v), axis=0), np.arange(n)]
    assert np.all(big > 0)


@pytest.mark.parametrize("shape, rank", [((2, 6), 2), ((3, 5), 2), ((4, 4), 4)])
def test_the_null_space_is_orthonormal_and_annihilated(shape, rank):
    rng = np.random.default_rng(sum(shape))
    a = rng.standard_normal((shape[0], rank)) @ rng.standard_normal((rank, shape[1]))
    got = null_space(a)
    assert got.shape == (shape[1], shape[1] - rank)
    assert got.shape == sl.null_space(a).shape
    assert np.allclose(a @ got, 0.0, atol=1e-12)
    assert np.allclose(got.T @ got, np.eye(got.shape[1]), atol=1e-12)
