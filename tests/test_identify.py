"""Input-Shaped System Identification (frequency part) on the simulated crane."""

import json
import subprocess
import sys

import pytest

from app.sysid.camera import Camera
from app.sysid.procedure import identify_frequencies
from plant import modes, nominal


def bridge_modes(c):
    return [m for m in modes(c) if abs(m.phi[0]) + abs(m.phi[1]) > 0.05]


def check(ident, c, tol=0.01):
    ref = bridge_modes(c)
    got = [m["frequency_hz"] for m in ident.modes]
    for m in ref:
        assert min(abs(g - m.frequency_hz) / m.frequency_hz for g in got) < tol
    return ref


def test_noise_free_recovers_modal_frequencies_and_shapes():
    c = nominal()
    ident = identify_frequencies(c, "bridge")
    ref = check(ident, c)
    assert len(ident.modes) == 3
    assert len(ident.iterations) >= 2  # shaped re-runs until nothing new
    assert ident.iterations[-1]["new_hz"] == []
    for m, r in zip(ident.modes, ref):
        # mode shape phi_2 : phi_1 from the fit vs the modal analysis
        assert m["shape"][1] == pytest.approx(r.phi[1] / r.phi[0], rel=0.05)


@pytest.mark.parametrize("seed", [1, 2])
def test_parametric_at_20db_with_dropouts(seed):
    c = nominal()
    ident = identify_frequencies(c, "bridge", Camera(snr_db=20, dropouts=15, seed=seed))
    check(ident, c)


def test_trolley_axis_finds_the_pendulum():
    c = nominal()
    ident = identify_frequencies(c, "trolley")
    f = [m["frequency_hz"] for m in ident.modes]
    assert min(abs(x - 0.40701) for x in f) / 0.40701 < 0.01


def test_identify_cli_json_and_errors():
    p = subprocess.run(
        [sys.executable, "-m", "app.cli", "identify", "--json", "--record", "40"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout)
    assert {"modes", "iterations", "modal_analysis_hz"} <= set(out)
    assert all(
        {"frequency_hz", "damping_ratio", "amplitude_deg", "shape"} <= set(m) for m in out["modes"]
    )
    for args in (
        ["--axis", "hoist"],
        ["--dropouts", "-1"],
        ["--noise-snr", "20", "--noise-peak", "4"],
    ):
        bad = subprocess.run(
            [sys.executable, "-m", "app.cli", "identify", *args],
            capture_output=True,
            text=True,
            timeout=60,
        )
        assert bad.returncode == 2 and bad.stderr.count("\n") == 1


def test_amplitude_identification_matches_modal_projection():
    import numpy as np

    from app.sysid.procedure import identify_amplitudes
    from plant import linearize, run_segments
    from plant.modal import modal_basis, modal_coordinates
    from shapers import half_bcb_shaper, residual_vibration

    c = nominal()
    ident = identify_frequencies(c, "bridge")
    amps = identify_amplitudes(c, ident)
    # direct: project the unshaped 1/2 BCB response onto the linear modes
    ta = 0.33
    seg_t = np.array([0.0, ta, ta + 60.0])
    acc = np.zeros((2, 6))
    acc[0, :2] = 1.0
    tr = run_segments(c, seg_t, acc, record_every=2)
    sel = tr.t > ta
    # the bridge coasts on: measure the pose relative to the moving trolleys
    com = tr.com[sel].copy()
    com[:, 0] -= tr.drive_pos[sel, 0] - tr.drive_pos[0, 0]
    eta = modal_coordinates(c, com, tr.quat[sel])
    freqs, vecs = modal_basis(c)
    T = linearize(c).angle_jacobian[:2]  # d(phi_1, phi_2)/dx
    for a in amps:
        k = int(np.argmin(np.abs(freqs - a["frequency_hz"])))
        eta_amp = 0.5 * np.ptp(eta[:, k])
        hook_amp = np.degrees(np.abs(T @ vecs[:, k]) * eta_amp)
        per_impulse = hook_amp / float(residual_vibration(half_bcb_shaper(ta), freqs[k]))
        np.testing.assert_allclose(a["per_impulse_deg"], per_impulse, rtol=0.05)


def test_one_mode_split_into_two_close_lines_counts_once():
    from app.sysid.estimators import ModeEstimate
    from app.sysid.issi import ModeSearch

    s = ModeSearch()
    new = s.add([ModeEstimate(0.5859, None, 3.0), ModeEstimate(0.5878, None, 0.2),
                 ModeEstimate(0.2841, None, 5.0)])  # fmt: skip
    assert [round(e.frequency_hz, 4) for e in new] == [0.2841, 0.5859]  # the larger line wins
    assert s.add([ModeEstimate(0.2850, None, 1.0)]) == []  # within 3 % of a known mode


def test_full_move_reference_in_the_linear_regime_matches_the_step_response():
    # at 5 % of the thesis acceleration (same t_a) the crane is linear: every mode's
    # per-impulse amplitude through the full-move reference and its 4-impulse total
    # shaper must equal the linear model's step response, scaled by the acceleration
    import numpy as np

    from app.sysid.procedure import identify_amplitudes
    from plant import step_amplitudes

    c = nominal().replace(max_accel=0.05, max_velocity=0.0165)
    ident = identify_frequencies(c, "bridge", move_m=0.1)
    check(ident, c)
    model = np.degrees(step_amplitudes(c, "bridge"))
    freqs = [m.frequency_hz for m in modes(c)]
    for a in identify_amplitudes(c, ident):
        k = int(np.argmin([abs(f - a["frequency_hz"]) for f in freqs]))
        np.testing.assert_allclose(a["per_impulse_deg"], model[k], rtol=0.01)


def test_the_fft_baseline_ends_at_the_thesis_noise_and_says_why():
    """Issue 30: the thesis' FFT peak picker at its noise (4 deg peak, 15 dropouts) finds
    peaks of noise run after run; each used to double the next ZV until one run took
    2^20 impulses. Now, on 20 seeds, every search ends within its 6 runs, no next shaper
    has more than 2^6 impulses, and a search that stops early says why. The parametric
    estimator at the same noise still finds the crane's three bridge modes."""
    from app.sysid.issi import MAX_FOUND
    from plant import axis_modes

    truth = [m.frequency_hz for m in axis_modes(nominal(), "bridge")]
    stopped = 0
    for seed in range(20):
        cam = Camera(noise_peak_deg=4.0, dropouts=15, seed=seed)
        ident = identify_frequencies(nominal(), "bridge", cam, "fft").to_dict()
        runs = ident["iterations"]
        assert 1 <= len(runs) <= 6
        assert len(ident["modes"]) <= MAX_FOUND
        for r in runs:  # every run's shaper: one ZV per believed mode at most
            assert r["shaper"] is None or len(r["shaper"]["times"]) <= 2**MAX_FOUND
        if ident["stopped"]:
            stopped += 1
            assert ident["stopped"].startswith(f"stopped after run {len(runs)}:")
    assert stopped >= 10  # the noise fools the FFT on most seeds
    ident = identify_frequencies(
        nominal(), "bridge", Camera(noise_peak_deg=4.0, dropouts=15, seed=2), "parametric"
    ).to_dict()
    found = [m["frequency_hz"] for m in ident["modes"]]
    assert len(truth) == 3 and ident["stopped"] is None
    for f in truth:
        assert min(abs(g - f) / f for g in found) < 0.01


def test_a_search_fed_noise_keeps_at_most_six_modes_and_stops():
    """Records of pure noise on top of one swing: the FFT finds up to 6 new peaks in
    each, which without a bound would join the modes (and double the next ZV) every run.
    The search believes at most 6 modes, then stops with the reason."""
    import numpy as np

    from app.sysid.issi import Issi

    issi = Issi("fft", max_runs=6)
    t = np.arange(0, 60, 1 / 30)
    rng = np.random.default_rng(7)
    while (run := issi.next_run()) is not None:
        y = np.sin(2 * np.pi * 0.38 * t) + 0.8 * rng.standard_normal(t.size)
        issi.take(t, np.column_stack([y, y]), run)
        assert len(issi.found) <= 6
        shaper = issi.search.shaper()
        assert shaper is None or shaper.n <= 2**6
    assert issi.stopped is not None and "at most 6 are believed" in issi.stopped
    assert len(issi.iterations) < 6


def test_the_tfest_like_baseline_misidentifies_at_the_thesis_noise_where_issi_does_not():
    """The thesis' negative result (ch. 2, Figs. 2.1-2.2): a plain transfer-function fit
    finds the three bridge modes on a clean record (within 1 %), but at 4 deg noise with
    15 dropouts it misses at least one of them, on most of seeds 0-9, reporting modes
    that are not there; ISSI finds all three on every one of those seeds."""
    from app.sysid.tf_fit import tf_baseline
    from plant import axis_modes

    c = nominal()
    truth = [m.frequency_hz for m in axis_modes(c, "bridge")]

    def misses(found: list[float]) -> list[float]:
        return [f for f in truth if not any(abs(g - f) / f < 0.01 for g in found)]

    clean = [m["frequency_hz"] for m in tf_baseline(c, Camera())]
    assert misses(clean) == []
    wrong = 0
    for seed in range(10):
        cam = Camera(noise_peak_deg=4.0, dropouts=15, seed=seed)
        fit = [m["frequency_hz"] for m in tf_baseline(c, cam)]
        wrong += bool(misses(fit))
        issi = identify_frequencies(c, "bridge", cam, "parametric").to_dict()
        assert misses([m["frequency_hz"] for m in issi["modes"]]) == [], seed
    assert wrong >= 6, wrong


def test_identify_prints_the_tf_baseline_beside_issi_and_refuses_it_for_records():
    p = subprocess.run([sys.executable, "-m", "app.cli", "identify", "--noise-peak", "4",
                        "--dropouts", "15", "--seed", "2", "--tf-baseline", "--json"],
                       capture_output=True, text=True, timeout=120)  # fmt: skip
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout)
    assert out["tf_baseline"] and len(out["modes"]) == 3
    bad = subprocess.run([sys.executable, "-m", "app.cli", "identify", "--csv", "x.csv",
                          "--tf-baseline"], capture_output=True, text=True, timeout=60)  # fmt: skip
    assert bad.returncode == 2 and "--tf-baseline" in bad.stderr
    assert len(bad.stderr.strip().splitlines()) == 1
    # the FFT baseline at the same noise: it says how many runs it took, and why it stopped
    fft = subprocess.run([sys.executable, "-m", "app.cli", "identify", "--noise-peak", "4",
                          "--dropouts", "15", "--seed", "2", "--estimator", "fft"],
                         capture_output=True, text=True, timeout=120)  # fmt: skip
    assert fft.returncode == 0, fft.stderr
    runs = int(fft.stdout.split(" runs (")[0].rsplit(" ", 1)[1])
    assert 1 <= runs <= 6 and f"stopped after run {runs}:" in fft.stdout
