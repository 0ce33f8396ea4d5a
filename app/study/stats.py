"""Statistics of operator studies: descriptives, one-way ANOVA, paired tests, effect sizes.

ANOVA and the paired t-test are computed here from their sums of squares (the tests
check them against scipy on the same data); p-values use scipy's F and t distributions.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import stats as sst


def describe(values: list[float]) -> dict:
    v = np.asarray([x for x in values if x is not None and math.isfinite(x)], float)
    if v.size == 0:
        return {"n": 0, "mean": None, "sd": None}
    return {
        "n": int(v.size),
        "mean": float(v.mean()),
        "sd": float(v.std(ddof=1)) if v.size > 1 else 0.0,
    }


def one_way_anova(groups: list[list[float]]) -> dict:
    """F = (SS_between / (k-1)) / (SS_within / (N-k)); eta^2 = SS_between / SS_total."""
    gs = [np.asarray(g, float) for g in groups if len(g) > 0]
    k = len(gs)
    n = sum(g.size for g in gs)
    if k < 2 or n <= k:
        return {"F": None, "p": None, "df": [k - 1, n - k], "eta_squared": None}
    grand = np.concatenate(gs).mean()
    ss_b = sum(g.size * (g.mean() - grand) ** 2 for g in gs)
    ss_w = sum(((g - g.mean()) ** 2).sum() for g in gs)
    df_b, df_w = k - 1, n - k
    if ss_w == 0:
        return {"F": math.inf, "p": 0.0, "df": [df_b, df_w], "eta_squared": 1.0}
    F = (ss_b / df_b) / (ss_w / df_w)
    return {"F": float(F), "p": float(sst.f.sf(F, df_b, df_w)), "df": [df_b, df_w],
            "eta_squared": float(ss_b / (ss_b + ss_w))}  # fmt: skip


def paired_tests(a: list[float], b: list[float]) -> dict:
    """Paired t (own arithmetic), Wilcoxon signed-rank (scipy), Cohen's d_z = mean(d)/sd(d)."""
    x, y = np.asarray(a, float), np.asarray(b, float)
    if x.size != y.size:
        raise ValueError("paired tests need equal-length samples")
    d = x - y
    n = d.size
    out: dict = {"n": int(n)}
    if n < 2 or np.all(d == d[0]):
        return {**out, "t": None, "p_t": None, "wilcoxon_p": None, "cohens_dz": None}
    sd = d.std(ddof=1)
    t = d.mean() / (sd / math.sqrt(n))
    out.update(t=float(t), p_t=float(2 * sst.t.sf(abs(t), n - 1)), cohens_dz=float(d.mean() / sd))
    try:
        out["wilcoxon_p"] = float(sst.wilcoxon(x, y).pvalue)
    except ValueError:
        out["wilcoxon_p"] = None
    return out


def study_statistics(trials: list[dict]) -> dict:
    """Per-condition descriptives, ANOVA on completion time, paired tests across participants."""
    done = [t for t in trials if t["status"] == "done" and not t["practice"]]
    out: dict = {"trials": len(trials), "completed": len(done), "conditions": {}}
    for cond in ("unshaped", "shaped"):
        rows = [t for t in done if t["setting"] == cond]
        out["conditions"][cond] = {
            k: describe([r[k] for r in rows])
            for k in ("completion_time_s", "button_pushes", "collisions")
        }
    groups = [
        [t["completion_time_s"] for t in done if t["setting"] == c] for c in ("unshaped", "shaped")
    ]
    out["anova"] = one_way_anova(groups)
    out["anova_button_pushes"] = one_way_anova(
        [[t["button_pushes"] for t in done if t["setting"] == c] for c in ("unshaped", "shaped")]
    )
    people = sorted({t["participant_id"] for t in done})
    means = {c: [] for c in ("unshaped", "shaped")}
    for p in people:
        for c in means:
            v = [
                t["completion_time_s"]
                for t in done
                if t["participant_id"] == p and t["setting"] == c
            ]
            means[c].append(float(np.mean(v)) if v else float("nan"))
    ok = [i for i in range(len(people)) if not any(math.isnan(means[c][i]) for c in means)]
    out["paired_by_participant"] = paired_tests(
        [means["unshaped"][i] for i in ok], [means["shaped"][i] for i in ok]
    )
    u, s = (
        out["conditions"]["unshaped"]["completion_time_s"],
        out["conditions"]["shaped"]["completion_time_s"],
    )
    if u["mean"] and s["mean"] is not None:
        out["completion_time_reduction"] = 1 - s["mean"] / u["mean"]
    return out
