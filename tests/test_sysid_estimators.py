"""Camera model, dropout detection and the modal estimators (issue 7, first part)."""

import numpy as np
import pytest

from app.sysid.camera import Camera, dropout_mask, gaps
from app.sysid.estimators import damped_sinusoids, fft_peaks
from plant import modes, nominal, run_segments

F = [0.38, 0.45, 0.79]


def synthetic(amps=(1.0, 0.8, 0.1), zeta=0.01, T=60.0):
    t = np.arange(0, T, 0.005)
    x = sum(
        a * np.exp(-zeta * 2 * np.pi * f * t) * np.cos(2 * np.pi * f * np.sqrt(1 - zeta**2) * t + i)
        for i, (f, a) in enumerate(zip(F, amps))
    )
    return t, x


def test_thesis_noise_scaling_and_snr():
    t, x = synthetic()
    _, clean = Camera().measure(t, x)
    _, y = Camera(noise_peak_deg=4.0, seed=1).measure(t, x)
    assert np.abs(y - clean).max() == pytest.approx(4.0)
    _, y = Camera(snr_db=20, seed=2).measure(t, x)
    n = y - clean
    snr = 20 * np.log10(np.sqrt(np.mean((clean - clean.mean()) ** 2)) / np.sqrt(np.mean(n**2)))
    assert snr == pytest.approx(20, abs=0.5)
    with pytest.raises(ValueError):
        Camera(noise_peak_deg=4, snr_db=20)


def test_dropout_detector_finds_planted_gaps():
    t, x = synthetic()
    ts, y = Camera(snr_db=20, seed=5).measure(t, x)
    planted = [(100, 106), (400, 412), (1000, 1003), (1500, 1509)]
    for a, b in planted:
        y[a:b] = 0.0
    assert gaps(dropout_mask(y)) == planted
    ts, y = Camera(snr_db=20, dropouts=15, seed=7).measure(t, x)
    found = gaps(dropout_mask(y))
    assert 1 <= len(found) <= 15
    assert all(np.all(y[a:b] == 0) for a, b in found)


@pytest.mark.parametrize("seed", [0, 1, 2, 3, 4])
def test_parametric_within_1pct_at_20db_with_dropouts(seed):
    t, x = synthetic()
    ts, y = Camera(snr_db=20, dropouts=15, seed=seed).measure(t, x)
    est = damped_sinusoids(ts, y)
    f = [e.frequency_hz for e in est]
    for target in F:
        assert min(abs(g - target) / target for g in f) < 0.01
    # damping ratios near the true 1 %, with stated uncertainties
    main = min(est, key=lambda e: abs(e.frequency_hz - 0.38))
    assert main.damping_ratio == pytest.approx(0.01, abs=0.003)
    assert main.frequency_sd_hz is not None and main.frequency_sd_hz < 0.002


def test_noise_free_simulated_crane_matches_modal_analysis():
    c = nominal()
    seg_t = np.array([0.0, 0.33, 60.33])  # the 1/2 BCB: accelerate t_a, then coast
    acc = np.zeros((2, 6))
    acc[0, :2] = 1.0
    tr = run_segments(c, seg_t, acc, record_every=2)
    phi1 = np.degrees(tr.angles(c.suspension_height)["phi_1"])
    sel = tr.t > 0.33
    ts, y = Camera(rate_hz=30).measure(tr.t[sel], phi1[sel])
    bridge = [m.frequency_hz for m in modes(c) if abs(m.phi[0]) > 0.1]
    for est in (damped_sinusoids(ts, y), fft_peaks(ts, y)):
        f = [e.frequency_hz for e in est]
        for fm in bridge:
            assert min(abs(g - fm) / fm for g in f) < 0.01
