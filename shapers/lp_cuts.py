"""A tall, dense LP (a few dozen columns, thousands of rows) solved by adding cuts.

SI's frequency-sampling LP has 60 amplitudes and one row per sample and polygon side:
4,000 dense rows for a wide band. Solved whole, HiGHS' dual simplex took 0.2-0.7 s per
duration, a dozen durations per design (issue 29's redraw, and a 0.1 % design that ran
past the 10 s budget on a loaded host). Only a few dozen rows are ever active at the
optimum, so we solve on a subset and add, per sample, its most violated side until none
is violated. Each round warm-starts from the last basis, which scipy's `linprog` cannot
do and HiGHS' own interface (highspy) can.

- A subset infeasible is the whole infeasible: fewer rows only relax the LP.
- The objective must not be zero: with every cost zero the dual simplex is dual
  degenerate everywhere and stalled for minutes on a 0.1 % design. The caller gives a
  generic cost (SI's: the amplitude-weighted mean time), which also makes the optimum
  one vertex, whatever the path to it.
- A round that stalls anyway (HiGHS' time limit) falls back to scipy on every row.
"""

from __future__ import annotations

import numpy as np

from .solvers import linprog

FEASIBILITY_TOL = 1e-9  # a row counts as met at or below rhs + this
ROUND_TIME_LIMIT_S = 2.0  # one warm round takes milliseconds; past this it has stalled
MAX_ROUNDS = 60


def _highs(cost: np.ndarray, lower: np.ndarray, upper: np.ndarray):
    import highspy  # imported on first use, like scipy.optimize (issue 34)

    h = highspy.Highs()
    h.setOptionValue("output_flag", False)
    h.setOptionValue("presolve", "off")  # dense rows, none redundant: presolve only costs
    h.setOptionValue("time_limit", ROUND_TIME_LIMIT_S)
    n = cost.size
    none = np.array([], dtype=np.int32)
    h.addCols(n, cost, lower, upper, 0, none, none, np.array([]))
    h.addRow(1.0, 1.0, n, np.arange(n, dtype=np.int32), np.ones(n))  # amplitudes sum to 1
    return h, highspy


def _add_rows(h, highspy, a: np.ndarray, b: np.ndarray) -> None:
    k, n = a.shape
    starts = (np.arange(k) * n).astype(np.int32)
    cols = np.tile(np.arange(n, dtype=np.int32), k)
    h.addRows(k, np.full(k, -highspy.kHighsInf), b, a.size, starts, cols, a.ravel())


def _whole(cost, a, b, lower, upper) -> np.ndarray | None:
    res = linprog(
        cost,
        A_ub=a,
        b_ub=b,
        A_eq=np.ones((1, cost.size)),
        b_eq=[1.0],
        bounds=list(zip(lower, upper, strict=True)),
        method="highs-ds",
        options={"presolve": False},
    )
    return res.x if res.status == 0 else None


def solve_simplex_lp(
    cost: np.ndarray,
    a: np.ndarray,
    b: np.ndarray,
    groups: int,
    lower: np.ndarray,
    upper: np.ndarray,
    first_every: int = 8,
) -> np.ndarray | None:
    """argmin cost.x subject to a x <= b, sum(x) = 1 and lower <= x <= upper, or None
    when infeasible.

    The rows of `a` come in `groups` blocks of equal length (SI: one block per polygon
    side, a row per sample in each). The first subset is every `first_every`-th row of
    each block; a round then adds, per row position, its most violated block.
    """
    m = b.size
    per = m // groups
    active = np.zeros(m, dtype=bool)
    active[np.arange(m) % per % first_every == 0] = True
    h, highspy = _highs(cost, lower, upper)
    _add_rows(h, highspy, a[active], b[active])
    status = highspy.HighsModelStatus
    for _ in range(MAX_ROUNDS):
        h.run()
        st = h.getModelStatus()
        if st in (status.kInfeasible, status.kUnboundedOrInfeasible):  # the box bounds x
            return None
        if st != status.kOptimal:
            break  # stalled: the whole LP decides
        x = np.asarray(h.getSolution().col_value)
        over = (a @ x - b).reshape(groups, per)
        worst = np.argmax(over, axis=0)
        rows = worst * per + np.arange(per)
        rows = rows[(over[worst, np.arange(per)] > FEASIBILITY_TOL) & ~active[rows]]
        if rows.size == 0:
            return x
        active[rows] = True
        _add_rows(h, highspy, a[rows], b[rows])
    return _whole(cost, a, b, lower, upper)
