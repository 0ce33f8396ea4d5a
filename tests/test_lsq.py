"""The modal fit's own least squares and chi2 tail (app/sysid/lsq.py, modal_fit), held to
closed forms and to scipy's answers on the same problems. scipy is the independent
reference here: the test imports it, `dualhoist identify` no longer does."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import least_squares
from scipy.special import chdtrc

import app.sysid.modal_fit as mf
from app.sysid.lsq import bounded_lsq

MODES = ((0.384, 0.004), (0.4537, 0.002), (0.796, 0.006))  # Hz, zeta: the bridge's three


def scipy_lsq(fun, x0, lo, hi, max_nfev=None):
    """scipy's trust-region reflective, as the modal fit called it before."""
    return least_squares(fun, x0, bounds=(lo, hi), x_scale="jac")


def record(seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Two hooks' free decay of the three modes at 30 Hz for 40 s, with camera-like noise
    and dropouts (exact zeros)."""
    rng = np.random.default_rng(seed)
    t = np.arange(0, 40, 1 / 30)
    Y = np.zeros((t.size, 2))
    for f, z in MODES:
        wn = 2 * np.pi * f
        wd = wn * np.sqrt(1 - z * z)
        for j in range(2):
            a, ph = rng.uniform(0.2, 1.0), rng.uniform(0, 2 * np.pi)
            Y[:, j] += a * np.exp(-z * wn * t) * np.cos(wd * t + ph)
    Y += rng.normal(0, 0.05, Y.shape)
    Y[rng.choice(t.size, 40, replace=False), 0] = 0.0
    Y[rng.choice(t.size, 40, replace=False), 1] = 0.0
    return t, Y


def weighted_cost(t, Y, fit: mf.ModalFit, sd) -> float:
    ch = mf._Channels.of(t, Y, None)
    theta = mf.theta_of([(m.frequency_hz, m.damping_ratio) for m in fit.modes])
    r = mf._project(ch, theta, 1 / np.asarray(sd))[2]
    return 0.5 * float(r @ r)


@pytest.mark.parametrize("seed", range(5))
def test_the_modal_fit_lands_where_scipy_s_does(seed, monkeypatch):
    t, Y = record(seed)
    ours = mf.fit_modes(t, Y)
    monkeypatch.setattr(mf, "bounded_lsq", scipy_lsq)
    theirs = mf.fit_modes(t, Y)
    assert len(ours.modes) == len(theirs.modes) == 3
    for a, b in zip(ours.modes, theirs.modes):
        assert a.frequency_hz == pytest.approx(b.frequency_hz, rel=1e-6)
        assert a.damping_ratio == pytest.approx(b.damping_ratio, abs=1e-5)
        assert a.frequency_sd_hz == pytest.approx(b.frequency_sd_hz, rel=1e-3)
    # the same weights for both: ours is no worse a minimum
    sd = theirs.noise_sd
    assert weighted_cost(t, Y, ours, sd) <= weighted_cost(t, Y, theirs, sd) * (1 + 1e-9)
    for f, _ in MODES:  # and both found the modes that made the record
        assert min(abs(m.frequency_hz - f) for m in ours.modes) < 0.002 * f


def test_rosenbrock_reaches_its_exact_minimum():
    # r = (10 (x1 - x0^2), 1 - x0): the minimum is x = (1, 1) with cost 0
    box = np.array([5.0, 5.0])
    res = bounded_lsq(lambda x: np.array([10 * (x[1] - x[0] ** 2), 1 - x[0]]),
                      np.array([-1.2, 1.0]), -box, box)  # fmt: skip
    assert res.x == pytest.approx([1.0, 1.0], abs=1e-7)
    assert res.cost < 1e-14


def test_a_bound_holds_where_the_optimum_lies_past_it():
    # y = 3 e^{-2t}, fitted with the rate held to [0, 1]: the rate stops on its bound, and
    # the amplitude is the exact linear least squares at rate 1
    t = np.linspace(0, 3, 200)
    y = 3 * np.exp(-2 * t)
    lo, hi = np.array([0.0, 0.0]), np.array([1.0, 10.0])
    res = bounded_lsq(lambda x: x[1] * np.exp(-x[0] * t) - y, np.array([0.5, 1.0]), lo, hi)
    e = np.exp(-t)
    assert res.x[0] == 1.0
    assert res.x[1] == pytest.approx(float(e @ y / (e @ e)), rel=1e-7)


def test_the_chi2_tail_is_scipy_s_for_odd_degrees():
    for k in (1, 3, 5, 7, 13, 21):
        for x in [*np.linspace(0, 60, 61), 150.0, 600.0]:
            want = float(chdtrc(k, x))
            assert mf.chi2_sf_odd(k, x) == pytest.approx(want, rel=1e-12, abs=1e-300)
    with pytest.raises(ValueError, match="odd"):
        mf.chi2_sf_odd(4, 1.0)
