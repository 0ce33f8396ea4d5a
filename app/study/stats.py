"""Statistics of operator studies: descriptives, one-way ANOVA, paired tests, effect sizes,
and a linear mixed model with the participant as a random effect.

ANOVA and the paired t-test are computed here from their sums of squares (the tests
check them against scipy on the same data); p-values use scipy's F and t distributions.
A measure with no variance gives an undefined test, with the reason, never p = 0.
The thesis' one-way ANOVA treats every trial as independent; trials of one participant
are not (pseudo-replication), which the mixed model and the per-participant paired tests
account for.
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
        return _undefined([k - 1, n - k], "fewer than two conditions, or one trial each")
    grand = np.concatenate(gs).mean()
    ss_b = sum(g.size * (g.mean() - grand) ** 2 for g in gs)
    ss_w = sum(((g - g.mean()) ** 2).sum() for g in gs)
    df_b, df_w = k - 1, n - k
    if ss_w == 0:  # F would be c / 0: no test can be made, whatever the means
        why = "no variance at all" if ss_b == 0 else "no variance within the conditions"
        return _undefined([df_b, df_w], why + ": every trial of a condition has one value")
    F = (ss_b / df_b) / (ss_w / df_w)
    return {"F": float(F), "p": float(sst.f.sf(F, df_b, df_w)), "df": [df_b, df_w],
            "eta_squared": float(ss_b / (ss_b + ss_w))}  # fmt: skip


def _undefined(df: list[int], why: str) -> dict:
    return {"F": None, "p": None, "df": df, "eta_squared": None, "undefined": why}


def mixed_model(trials: list[dict], key: str = "completion_time_s") -> dict:
    """key ~ shaped + (1 | participant), REML (statsmodels MixedLM): the shaping effect
    with the participants' own levels as a random intercept."""
    rows = [t for t in trials if t.get(key) is not None]
    people = sorted({t["participant_id"] for t in rows})
    y = np.array([float(t[key]) for t in rows])
    if len(people) < 2 or len({t["setting"] for t in rows}) < 2:
        return {"effect": None, "undefined": "needs two participants and both conditions"}
    if np.ptp(y) == 0:
        return {"effect": None, "undefined": "no variance at all"}
    import warnings

    import statsmodels.api as sm

    X = sm.add_constant(np.array([t["setting"] == "shaped" for t in rows], float))
    groups = np.array([people.index(t["participant_id"]) for t in rows])
    note = None
    # statsmodels' warnings (convergence, a singular random-effects covariance) are turned
    # into what this returns, not printed into a user's terminal
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            fit = sm.MixedLM(y, X, groups).fit(reml=True)
            fit_error = None if fit.converged else "did not converge"
        except (np.linalg.LinAlgError, ValueError) as exc:
            fit_error = str(exc)
        if fit_error is not None:
            # Participants alike (their variance at the boundary, 0) make the gradient
            # fit's Hessian singular; Powell's search needs none, and there the model is
            # ordinary least squares, as it should be
            try:
                fit = sm.MixedLM(y, X, groups).fit(reml=True, method="powell")
            except (np.linalg.LinAlgError, ValueError) as exc:
                return {"effect": None, "undefined": f"the mixed model did not fit: {exc}"}
            if not fit.converged:
                return {"effect": None, "undefined": f"the mixed model did not fit: {fit_error}"}
            note = f"fitted by Powell's method: the default fit failed ({fit_error})"
    se = float(fit.bse[1])
    out = {
        "effect": float(fit.params[1]),  # shaped minus unshaped
        "se": se,
        "p": float(fit.pvalues[1]) if math.isfinite(se) and se > 0 else None,
        "intercept": float(fit.params[0]),
        "participant_var": float(np.asarray(fit.cov_re)[0, 0]),
        "residual_var": float(fit.scale),
        "participants": len(people),
        "trials": len(rows),
    }
    if note:
        out["note"] = note
    return out


def per_participant(done: list[dict], key: str = "completion_time_s") -> dict:
    """Each participant's paired test: unshaped vs shaped at the same distance."""
    out = {}
    for p in sorted({t["participant_id"] for t in done}):
        mine = [t for t in done if t["participant_id"] == p]
        pairs = []
        for d in sorted({t.get("distance_m") for t in mine}, key=str):
            at = [t for t in mine if t.get("distance_m") == d]
            u = [t[key] for t in at if t["setting"] == "unshaped"]
            s = [t[key] for t in at if t["setting"] == "shaped"]
            if u and s:
                pairs.append((float(np.mean(u)), float(np.mean(s))))
        out[p] = paired_tests([a for a, _ in pairs], [b for _, b in pairs])
    return out


def paired_tests(a: list[float], b: list[float]) -> dict:
    """Paired t (own arithmetic), Wilcoxon signed-rank (scipy), Cohen's d_z = mean(d)/sd(d)."""
    x, y = np.asarray(a, float), np.asarray(b, float)
    if x.size != y.size:
        raise ValueError("paired tests need equal-length samples")
    d = x - y
    n = d.size
    out: dict = {"n": int(n)}
    if n < 2 or np.all(d == d[0]):
        why = "fewer than two pairs" if n < 2 else "every pair differs by the same amount"
        return {**out, "t": None, "p_t": None, "wilcoxon_p": None, "cohens_dz": None,
                "undefined": why}  # fmt: skip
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
    practice = sum(1 for t in trials if t["practice"])
    out: dict = {"trials": len(trials), "practice_trials": practice,
                 "recorded": len(trials) - practice, "completed": len(done),
                 "conditions": {}}  # fmt: skip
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
    out["per_participant"] = per_participant(done)
    out["mixed_model"] = mixed_model(done)
    out["mixed_model_button_pushes"] = mixed_model(done, "button_pushes")
    u, s = (
        out["conditions"]["unshaped"]["completion_time_s"],
        out["conditions"]["shaped"]["completion_time_s"],
    )
    if u["mean"] and s["mean"] is not None:
        out["completion_time_reduction"] = 1 - s["mean"] / u["mean"]
    return out
