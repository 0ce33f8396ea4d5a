"""Closed-form shapers against independent derivations (phasor sums, closed forms)."""

import numpy as np
import pytest

from shapers import (
    ei2_shaper,
    ei3_shaper,
    ei_shaper,
    insensitivity,
    residual_vibration,
    ummv_shaper,
    umzv_shaper,
    zv_shaper,
    zvd_shaper,
    zvdd_shaper,
)
from shapers.closed_form import umzv_fit_times

ZETAS = [0.0, 0.01, 0.05, 0.1, 0.3]


def phasor_v(times, amps, f, zeta):
    """V straight from the SPEC definition, one frequency at a time, no vectorization."""
    w = 2 * np.pi * f
    wd = w * np.sqrt(1 - zeta**2)
    c = sum(a * np.exp(zeta * w * t) * np.cos(wd * t) for t, a in zip(times, amps))
    s = sum(a * np.exp(zeta * w * t) * np.sin(wd * t) for t, a in zip(times, amps))
    return np.exp(-zeta * w * times[-1]) * np.hypot(c, s)


@pytest.mark.parametrize("zeta", ZETAS)
@pytest.mark.parametrize("fn", [zv_shaper, zvd_shaper, zvdd_shaper, umzv_shaper])
def test_zero_vibration_at_design(fn, zeta):
    s = fn(0.41, zeta)
    assert phasor_v(s.times, s.amplitudes, 0.41, zeta) < 1e-10
    assert residual_vibration(s, 0.41, zeta) < 1e-10


def test_vectorized_v_matches_definition():
    s = zvd_shaper(0.4, 0.07).convolve(umzv_shaper(0.8, 0.02))
    f = np.linspace(0.05, 3, 37)
    for z in (0.0, 0.04):
        ref = [phasor_v(s.times, s.amplitudes, fi, z) for fi in f]
        np.testing.assert_allclose(residual_vibration(s, f, z), ref, rtol=1e-12, atol=1e-14)
    # broadcasting over (f, zeta) grid
    grid = residual_vibration(s, f[:, None], np.array([0.0, 0.04])[None, :])
    assert grid.shape == (f.size, 2)


@pytest.mark.parametrize("zeta", [0.0, 0.05])
def test_uniform_grid_fast_path_matches_definition(zeta):
    s = zvd_shaper(0.38).convolve(zvd_shaper(0.45)).convolve(zvd_shaper(0.79))
    f = np.linspace(0.0, 3.0, 2000)  # uniform: takes the angle-addition path
    ref = np.array([phasor_v(s.times, s.amplitudes, fi, zeta) for fi in f])
    np.testing.assert_allclose(residual_vibration(s, f, zeta), ref, rtol=0, atol=1e-12)


def test_undamped_zv_is_cosine_and_zvd_its_square():
    f0 = 0.41
    f = np.linspace(0.01, 3.0, 500)
    expect = np.abs(np.cos(np.pi * f / (2 * f0)))
    np.testing.assert_allclose(residual_vibration(zv_shaper(f0), f), expect, atol=1e-12)
    np.testing.assert_allclose(residual_vibration(zvd_shaper(f0), f), expect**2, atol=1e-12)
    np.testing.assert_allclose(residual_vibration(zvdd_shaper(f0), f), expect**3, atol=1e-12)


def test_zv_suppresses_odd_multiples():
    s = zv_shaper(0.4)
    assert residual_vibration(s, [1.2, 2.0], 0.0) == pytest.approx([0, 0], abs=1e-12)


def test_zv_damped_amplitudes_closed_form():
    z = 0.1
    k = np.exp(-z * np.pi / np.sqrt(1 - z**2))
    s = zv_shaper(0.5, z)
    np.testing.assert_allclose(s.amplitudes, [1 / (1 + k), k / (1 + k)])
    assert s.duration == pytest.approx(1 / (2 * 0.5 * np.sqrt(1 - z**2)))


@pytest.mark.parametrize("vtol", [0.02, 0.05, 0.1])
def test_undamped_ei_band_edges(vtol):
    f0 = 0.4
    s = ei_shaper(f0, 0.0, vtol)
    assert residual_vibration(s, f0) == pytest.approx(vtol, abs=1e-12)
    # |(1-V)/2 + (1+V)/2 cos(pi r)| = V at cos(pi r) = (3V-1)/(1+V)
    r_lo = np.arccos((3 * vtol - 1) / (1 + vtol)) / np.pi
    lo, hi, width = insensitivity(s, f0, 0.0, vtol)
    assert lo == pytest.approx(r_lo * f0, rel=1e-7)
    assert hi == pytest.approx((2 - r_lo) * f0, rel=1e-7)
    assert width == pytest.approx(2 * (1 - r_lo), rel=1e-6)


@pytest.mark.parametrize("zeta", [0.02, 0.1, 0.2])
def test_damped_ei_peaks_at_vtol_on_design(zeta):
    f0, vt = 0.45, 0.05
    s = ei_shaper(f0, zeta, vt)
    assert s.gain == pytest.approx(1.0)
    v0 = phasor_v(s.times, s.amplitudes, f0, zeta)
    assert v0 == pytest.approx(vt, abs=1e-9)
    h = 1e-5
    dv = phasor_v(s.times, s.amplitudes, f0 + h, zeta) - phasor_v(
        s.times, s.amplitudes, f0 - h, zeta
    )
    assert abs(dv / (2 * h)) < 1e-5  # a hump, not a slope
    f = np.linspace(0.6 * f0, 1.4 * f0, 4001)
    v = residual_vibration(s, f, zeta)
    assert v[f < f0].min() < 1e-4 and v[f > f0].min() < 1e-4  # zeros either side


@pytest.mark.parametrize("zeta", [0.0, 0.05])
def test_multi_hump_ei(zeta):
    f0, vt = 0.4, 0.05
    s2, s3 = ei2_shaper(f0, zeta, vt), ei3_shaper(f0, zeta, vt)
    assert (s2.n, s3.n) == (4, 5)
    assert residual_vibration(s2, f0, zeta) < 1e-9  # the 2-hump EI is zero at f0
    assert residual_vibration(s3, f0, zeta) == pytest.approx(vt, abs=1e-9)
    for s in (s2, s3):
        f = np.linspace(0.5 * f0, 1.5 * f0, 6001)
        v = residual_vibration(s, f, zeta)
        inner = np.arange(1, f.size - 1)
        peaks = v[inner][(v[inner] > v[inner - 1]) & (v[inner] > v[inner + 1])]
        near = peaks[peaks < 0.5]
        np.testing.assert_allclose(near, vt, atol=2e-6)  # every hump exactly V_tol
    # more humps buy more insensitivity
    w1 = insensitivity(ei_shaper(f0, zeta, vt), f0, zeta, vt)[2]
    w2 = insensitivity(s2, f0, zeta, vt)[2]
    w3 = insensitivity(s3, f0, zeta, vt)[2]
    assert w1 < w2 < w3


def test_umzv_undamped_and_third_harmonic():
    f0 = 0.4
    s = umzv_shaper(f0)
    np.testing.assert_allclose(s.times, [0, 1 / (6 * f0), 1 / (3 * f0)])
    np.testing.assert_array_equal(s.amplitudes, [1, -1, 1])
    # 1 - e^{i pi} + e^{i 2 pi} = 3
    assert residual_vibration(s, 3 * f0) == pytest.approx(3.0, abs=1e-12)


@pytest.mark.parametrize("zeta", [0.02, 0.1, 0.2])
def test_umzv_damped_exact_and_published_fit_close(zeta):
    s = umzv_shaper(0.4, zeta)
    assert phasor_v(s.times, s.amplitudes, 0.4, zeta) < 1e-10
    # the published cubic fit is an approximation of the same times
    np.testing.assert_allclose(s.times, umzv_fit_times(0.4, zeta), rtol=0.02, atol=1e-3)


def test_ummv_amplifies_design_mode_300_percent():
    s = ummv_shaper(0.45)
    assert residual_vibration(s, 0.45) == pytest.approx(3.0, abs=1e-12)
    f = np.linspace(0.01, 0.9, 2000)
    assert residual_vibration(s, f).max() <= 3.0 + 1e-12


@pytest.mark.parametrize(
    "call",
    [
        lambda: zv_shaper(-0.4),
        lambda: zv_shaper(0.0),
        lambda: zv_shaper(float("nan")),
        lambda: zvd_shaper(0.4, 1.0),
        lambda: umzv_shaper(0.4, -0.1),
        lambda: ei_shaper(0.4, 0.0, 0.0),
        lambda: ei_shaper(0.4, 0.0, float("nan")),
    ],
)
def test_bad_mode_inputs_raise(call):
    with pytest.raises(ValueError):
        call()


@pytest.mark.parametrize("shaper", [ei_shaper, ei2_shaper, ei3_shaper])
def test_ei_with_a_vanishing_v_tol_is_refused_clearly(shaper):
    # the humps merge below 1e-3 (the schemathesis long run found an IndexError here)
    with pytest.raises(ValueError, match="vtol"):
        shaper(0.4, 0.2, 1e-10)
    s = shaper(0.4, 0.2, 1e-3)  # the smallest V_tol the table accepts still designs
    assert residual_vibration(s, 0.4, 0.2) <= 1e-3 + 1e-9


@pytest.mark.parametrize("vtol", [0.01, 0.05, 0.2])
def test_zv_band_edges_to_the_last_bits(vtol):
    # undamped ZV: V = |cos(pi f / (2 f0))|, so V <= vtol for f / f0 within
    # 1 -+ (2 / pi) asin(vtol); the refined edges reach that to rounding (at vtol plus
    # the 1e-9 slack insensitivity grants a design that touches vtol exactly)
    f0 = 0.4
    lo, hi, width = insensitivity(zv_shaper(f0), f0, 0.0, vtol)
    half = 2 / np.pi * np.arcsin(vtol + 1e-9)
    assert lo == pytest.approx((1 - half) * f0, rel=1e-12)
    assert hi == pytest.approx((1 + half) * f0, rel=1e-12)
    assert width == pytest.approx(2 * half, rel=1e-10)
