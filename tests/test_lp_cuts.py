"""SI's LP solved by adding cuts (shapers/lp_cuts.py) against scipy's HiGHS on every row:
the same verdict at every duration, and the same optimum (the cost makes it one vertex)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import linprog

from shapers.lp_cuts import solve_simplex_lp
from shapers.si import POLYGON_SIDES, FrequencyRange, frequency_samples, sampling_lp

CASES = [
    ([FrequencyRange(0.38, 0.42, 0.0, 0.05)], (1.0, 1.6, 1.9, 2.5)),
    ([FrequencyRange(0.35, 0.45, 0.05, 0.05), FrequencyRange(0.75, 0.85, 0.02, 0.05)],
     (2.0, 3.0, 4.0)),
    ([FrequencyRange(0.08, 0.72, 0.0, 0.001)], (24.0, 28.8, 29.9, 33.6)),
]  # fmt: skip


def _lp(duration: float, ranges):
    return sampling_lp(duration, frequency_samples(ranges, duration, 1.0))


@pytest.mark.parametrize("ranges,durations", CASES)
def test_cuts_give_the_whole_lps_verdict_and_optimum(ranges, durations):
    verdicts = []
    for d in durations:
        cost, a, b, lo, hi = _lp(d, ranges)
        got = solve_simplex_lp(cost, a, b, POLYGON_SIDES, lo, hi)
        ref = linprog(cost, A_ub=a, b_ub=b, A_eq=np.ones((1, cost.size)), b_eq=[1.0],
                      bounds=list(zip(lo, hi)), method="highs")  # fmt: skip
        assert (got is not None) == (ref.status == 0), d
        verdicts.append(got is not None)
        if got is None:
            continue
        assert np.max(a @ got - b) <= 1e-7 and abs(got.sum() - 1) < 1e-9
        assert np.all(got >= lo - 1e-9) and np.all(got <= hi + 1e-9)
        assert cost @ got == pytest.approx(ref.fun, abs=1e-7)
    assert True in verdicts and False in verdicts  # each case spans the boundary
