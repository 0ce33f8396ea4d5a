"""Identification at the thesis' noise level (issue 15): exactly the crane's modes, no
mode out of pure noise, weak modes confirmed through SMA runs."""

import numpy as np
import pytest
from linear_crane import camera, recorder, residual_v

from app.sysid.camera import Camera
from app.sysid.issi import Issi, run_procedure
from app.sysid.modal_fit import fit_modes
from app.sysid.procedure import identify_frequencies
from plant import modes, nominal
from shapers import parse_spec


def bridge_reference(c) -> list[float]:
    """The bridge modes from the modal analysis, checked first against a pendulum: with
    parallel cables the trolley-direction swing is a simple pendulum, f = sqrt(g/L)/2pi."""
    ms = modes(c)
    trolley = [m.frequency_hz for m in ms if abs(m.shape["theta_1"]) > 0.5]
    pendulum = np.sqrt(c.gravity / c.cable_length_1) / (2 * np.pi)
    assert trolley == [pytest.approx(pendulum, rel=1e-6)]
    return [m.frequency_hz for m in ms if max(abs(m.shape["phi_1"]), abs(m.shape["phi_2"])) > 0.1]


@pytest.mark.parametrize("seed", [0, 1, 2, 3, 5, 8])
def test_thesis_noise_finds_exactly_the_three_bridge_modes(seed):
    c = nominal()
    ref = bridge_reference(c)
    assert len(ref) == 3
    cam = Camera(noise_peak_deg=4.0, dropouts=15, seed=seed)
    ident = identify_frequencies(c, "bridge", cam)
    found = sorted(m["frequency_hz"] for m in ident.modes)
    assert len(found) == 3, found  # nothing spurious
    for f, r in zip(found, ref):
        assert abs(f - r) / r < 0.01
    for m in ident.modes:  # uncertainties and a damping estimate come with every mode
        assert 0 < m["frequency_sd_hz"] < 0.005 and abs(m["damping_ratio"]) < 0.01


def test_the_unshaped_first_run_alone_shows_all_three_at_20_db():
    from app.sysid.procedure import reference_record

    c = nominal()
    ref = bridge_reference(c)
    for seed in range(4):
        t, y1, y2 = reference_record(c, "bridge", None, 60.0, Camera(snr_db=20, seed=seed))
        fit = fit_modes(t, np.column_stack([y1, y2]))
        found = [m.frequency_hz for m in fit.modes]
        assert len(found) == 3 and all(abs(f - r) / r < 0.01 for f, r in zip(found, ref))


@pytest.mark.parametrize("seed", range(6))
def test_pure_noise_reports_no_mode(seed):
    t = np.arange(0.0, 60.0, 1 / 30)
    Y = camera(np.zeros((t.size, 2)), 1.0, seed, dropouts=15)
    fit = fit_modes(t, Y)
    assert fit.modes == []
    # the noise estimate is the noise: the sd the camera added
    assert fit.noise_sd == [pytest.approx(1.0, rel=0.05)] * 2
    # a whole identification on a crane with no modes: nothing, even after an SMA run
    silent = recorder([(0.5, 0.0, (0.0, 0.0))], 1.0, seed)
    issi = run_procedure(silent, Issi(confirm=(0.9,)))
    assert issi.found == []
    assert 0.9 in issi.rejected  # its SMA run showed nothing there
    sma = [it for it in issi.iterations if it["kind"] == "confirm"]
    assert sma and all(it["rejected"] and not it["confirmed"] for it in sma)


# three modes of the test's choosing; the third is weak: too weak for the band-wide test
# in the unshaped run, visible once an SMA run amplifies it
WEAK = [(0.40, 0.0, (3.0, 2.0)), (0.62, 0.0, (1.0, -0.8)), (1.10, 0.0, (0.12, 0.12))]


def test_a_weak_mode_is_confirmed_through_an_sma_run():
    issi = run_procedure(recorder(WEAK, 1.0, seed=6), Issi())
    first = issi.iterations[0]
    assert all(abs(f - 1.10) > 0.03 for f in first["peaks_hz"])  # the first run misses it
    assert first["opened"]["frequency_hz"] == pytest.approx(1.10, rel=0.03)  # a candidate
    sma = [it for it in issi.iterations if it["kind"] == "confirm"]
    assert len(sma) == 1 and sma[0]["confirmed"]
    # the SMA run amplified the candidate and suppressed the modes known then
    sh = parse_spec(sma[0]["spec"])
    assert residual_v(sh, 1.10) > 1.5
    assert residual_v(sh, 0.40) < 0.01 and residual_v(sh, 0.62) < 0.01
    found = [m.frequency_hz for m in issi.found]
    assert len(found) == 3
    for f, (true, _, _) in zip(found, WEAK):
        assert abs(f - true) / true < 0.005


def test_asked_for_frequency_gets_its_sma_run():
    # seed 9 shows no candidate at all: the user's --confirm still settles the mode
    plain = run_procedure(recorder(WEAK, 1.0, seed=9), Issi())
    assert all(abs(m.frequency_hz - 1.10) > 0.03 for m in plain.found)
    asked = run_procedure(recorder(WEAK, 1.0, seed=9), Issi(confirm=(1.09,)))
    assert any(abs(m.frequency_hz - 1.10) < 0.005 * 1.10 for m in asked.found)
    (sma,) = [it for it in asked.iterations if it["kind"] == "confirm"]
    assert sma["candidate_hz"] == 1.09 and sma["confirmed"]


def test_sd_is_calibrated_on_a_known_mode():
    """Over seeds, the true frequency lies within 2 sd about 95 % of the time (a coarse
    check here; the bench counts 100 seeds)."""
    t = np.arange(0.0, 60.0, 1 / 30)
    clean = np.column_stack([np.cos(2 * np.pi * 0.5 * t + 0.2), 0.5 * np.cos(2 * np.pi * 0.5 * t)])
    inside = 0
    for seed in range(40):
        fit = fit_modes(t, camera(0.3 * clean, 1.0, seed, dropouts=0))
        m = fit.modes[0]
        inside += abs(m.frequency_hz - 0.5) <= 2 * m.frequency_sd_hz
    assert inside >= 34  # 95 % of 40 is 38; binomial 5th percentile is 36


def test_a_test_at_a_known_frequency_sees_what_the_band_wide_search_cannot():
    """At a mode's own frequency the test pays for a few frequencies, not the band's
    hundreds: a mode at the edge of detection passes it more often, and nothing is found
    where there is nothing."""
    from app.sysid.modal_fit import confirm_at

    t = np.arange(0.0, 60.0, 1 / 30)
    w = 2 * np.pi * 1.1
    clean = np.column_stack([0.13 * np.cos(w * t), 0.13 * np.cos(w * t + 0.5)])
    band = here = elsewhere = 0
    for seed in range(20):
        Y = camera(clean, 1.0, seed)
        fit = fit_modes(t, Y)
        band += bool(fit.modes)
        here += confirm_at(t, Y, 1.09, base=fit)[0] is not None
        elsewhere += confirm_at(t, Y, 1.6, base=fit)[0] is not None
    assert here >= band + 4 and elsewhere == 0
