"""SI and SMA designs: constraints re-checked independently on dense grids."""

import numpy as np
import pytest

from shapers import (
    FrequencyRange,
    TargetMode,
    ei_shaper,
    residual_vibration,
    si_shaper,
    sma_design,
)
from shapers.sma import sma_initial_guess


def test_si_one_range_matches_ei_duration():
    f0 = 0.4
    # insensitivity 0.4: the band EI achieves at 5 % (0.8 f0 .. 1.2 f0)
    s = si_shaper(FrequencyRange(0.8 * f0, 1.2 * f0, 0.0, 0.05))
    f = np.linspace(0.8 * f0, 1.2 * f0, 20001)
    assert residual_vibration(s, f).max() <= 0.05 + 1e-9
    assert np.all(s.amplitudes >= 0) and s.gain == pytest.approx(1.0)
    assert s.duration == pytest.approx(ei_shaper(f0).duration, rel=0.02)


def test_si_several_ranges_with_damping():
    ranges = [
        FrequencyRange(0.34, 0.42, 0.065, 0.05),
        FrequencyRange(0.75, 0.83, 0.03, 0.05),
    ]
    s = si_shaper(ranges)
    for r in ranges:
        f = np.linspace(r.f_low, r.f_high, 20001)
        assert residual_vibration(s, f, r.zeta).max() <= r.v_tol + 1e-9
    assert s.gain == pytest.approx(1.0)


def test_si_deterministic():
    r = [FrequencyRange(0.35, 0.45), FrequencyRange(0.7, 0.8)]
    assert si_shaper(r) == si_shaper(r)


def test_si_infeasible_raises():
    # 1e-4 over a 3:1 band inside 2 periods cannot be had
    with pytest.raises(ValueError, match="infeasible"):
        si_shaper(FrequencyRange(0.2, 0.6, 0.0, 1e-4), max_periods=2)


def test_si_bad_ranges():
    with pytest.raises(ValueError):
        FrequencyRange(0.5, 0.4)
    with pytest.raises(ValueError):
        FrequencyRange(-0.1, 0.4)
    with pytest.raises(ValueError):
        FrequencyRange(0.3, 0.4, zeta=1.0)


@pytest.fixture(scope="module")
def thesis_sma():
    # Miller (2015) Table 2.1: amplify 0.45 Hz to >= 65 %, suppress 0.38 and 0.79 Hz to 0
    return sma_design([TargetMode(0.38), TargetMode(0.79)], TargetMode(0.45, bound=0.65))


def test_sma_thesis_case_meets_constraints(thesis_sma):
    s = thesis_sma.shaper
    np.testing.assert_array_equal(s.amplitudes, (-1.0) ** np.arange(s.n))
    assert s.gain == pytest.approx(1.0)
    v = residual_vibration(s, [0.38, 0.79, 0.45])
    assert v[0] < 1e-6 and v[1] < 1e-6
    assert v[2] >= 0.65 - 1e-6


def test_sma_shorter_than_initial_guess(thesis_sma):
    g = sma_initial_guess([TargetMode(0.38), TargetMode(0.79)], TargetMode(0.45))
    # the guess: UM-ZV(0.38) * UM-ZV(0.79) * UM-MV(0.45): T/3 + T/3 + T
    assert g.duration == pytest.approx(1 / (3 * 0.38) + 1 / (3 * 0.79) + 1 / 0.45)
    assert thesis_sma.shaper.duration < g.duration
    assert thesis_sma.shaper.n < g.n


def test_sma_ka_raises_amplification_and_damped_modes():
    sup = [TargetMode(0.38, 0.05), TargetMode(0.79, 0.03)]
    base = sma_design(sup, TargetMode(0.45, 0.02))
    more = sma_design(sup, TargetMode(0.45, 0.02), k_a=1.3)
    va = float(residual_vibration(more.shaper, 0.45, 0.02))
    assert va >= 1.3 * base.va_initial - 1e-6
    for m in sup:
        assert residual_vibration(more.shaper, m.frequency_hz, m.damping_ratio) < 1e-6


@pytest.mark.parametrize("amp_hz, sup_hz", [(0.4538, (0.3842, 0.7959)), (0.3842, (0.4538, 0.7959))])
def test_sma_search_shortcuts_find_what_the_whole_search_finds(monkeypatch, amp_hz, sup_hz):
    """Two shortcuts of the search: counts stop after two in a row that shorten nothing,
    and a count with as many zero-vibration equations as gaps is solved for its roots.
    The whole search (every count to 15) finds the same shaper."""
    import shapers.sma as sma

    sup, amp = [TargetMode(f) for f in sup_hz], TargetMode(amp_hz)
    quick = sma_design(sup, amp).shaper
    monkeypatch.setattr(sma, "IDLE_COUNTS", 99)
    whole = sma_design(sup, amp).shaper
    assert quick.n == whole.n and quick.duration == pytest.approx(whole.duration, rel=1e-6)
    assert max(residual_vibration(quick, list(sup_hz))) < 1e-6


def test_sma_relaxed_vj_allows_residual_up_to_bound():
    r = sma_design(
        [TargetMode(0.38, bound=0.05), TargetMode(0.79, bound=0.05)], TargetMode(0.45, bound=0.65)
    )
    v = residual_vibration(r.shaper, [0.38, 0.79, 0.45])
    assert v[0] <= 0.05 + 1e-6 and v[1] <= 0.05 + 1e-6 and v[2] >= 0.65 - 1e-6


def test_sma_refuses_a_mode_both_suppressed_and_amplified_at_once():
    # V(f) is one number: V <= 0.05 and V >= 0.5 at the same mode cannot both hold, so
    # no search is needed to say so (the search took 9 s to give up)
    with pytest.raises(ValueError, match="both suppressed .* and amplified"):
        sma_design([TargetMode(0.38, bound=0.05), TargetMode(0.79)], TargetMode(0.38, bound=0.5))
    # the same frequency at another damping is another mode: searched, and designed
    r = sma_design([TargetMode(0.38, 0.0, bound=0.05)], TargetMode(0.38, 0.2, bound=0.06))
    assert r.shaper.n >= 3


def test_sma_infeasible_raises():
    with pytest.raises(ValueError, match="infeasible|beyond"):
        sma_design(
            [TargetMode(0.38), TargetMode(0.79)], TargetMode(0.45, bound=8.5), max_impulses=7
        )


def test_sma_stops_two_counts_past_the_last_that_shortened_by_one_percent():
    """The Design tab's SMA with f1 typed as 0.3752 (the bridge's twist amplified, its roll
    suppressed): 7 impulses, and counts 9 and 11 only tie it (pruned back to 7, a few ulp
    shorter). Two zero-vibration modes need 5 impulses at least (two equations each, plus
    one), so the search runs 5, 7, then the two idle counts 9 and 11, and no more. A tie
    once restarted the idle count."""
    sup = [TargetMode(0.3752), TargetMode(0.7958694634560521)]
    r = sma_design(sup, TargetMode(0.45383277842751285))
    assert r.shaper.n == 7
    assert r.counts == (5, 7, 9, 11)
    v = residual_vibration(r.shaper, [m.frequency_hz for m in sup])
    assert max(v) < 1e-6
