"""Fit the operator population to the thesis' human figures (`dualhoist study calibrate`).

Targets (Miller 2015 ch. 5, SPEC sec. 6): in the CBO study shaping took mean completion
time from 35 s to 18 s; in the MBO study it cut it by 47 %; the ANOVAs' F(1,118) = 173
(CBO) and F(1,54) = 27.73 (MBO) say how large the effect was beside the operators'
spread: eta^2 = F / (F + df_within) = 0.594 and 0.339, which (unlike F) does not grow with
the number of trials; and shaping cut button pushes. The studies run with the thesis'
participant counts (CBO 15, MBO 7), so the fitted figures are the ones a study of that
size gives. From a start point, a coordinate search over SEARCHED (each factor in STEPS,
SWEEPS times) minimizes
    J = ((T_cbo_unshaped - 35) / 35)^2 + ((T_cbo_shaped - 18) / 18)^2 + (cut_mbo - 0.47)^2
      + (eta2_cbo - 0.594)^2 + (eta2_mbo - 0.339)^2
      + PUSH_WEIGHT * sum over CBO, MBO of max(0, pushes_shaped / pushes_unshaped - PUSH_RATIO)^2
with the same virtual participants (the seed) at every point, so J is deterministic.
The studies run as the protocols do (the study-measured crane, the thesis' shapers)
but without practice: the bot does not learn and draws each trial's noise on its own,
so practice changes no recorded trial (tests/test_study_measured.py), only the time.
The result, every point tried and the command that made it are stored in
app/study/operators.json; `Population.calibrated()` reads it.
"""

from __future__ import annotations

import json
import tempfile
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace
from multiprocessing import get_context

from app.study.bot import FIT_FILE, Population

# eta^2 of a one-way ANOVA from its F: F df_b / (F df_b + df_w), df_b = 1 here
ETA2 = {"cbo": 173.0 / (173.0 + 118), "mbo": 27.73 / (27.73 + 54)}
TARGETS = {"cbo_unshaped_s": 35.0, "cbo_shaped_s": 18.0, "mbo_cut": 0.47,
           "cbo_eta2": ETA2["cbo"], "mbo_eta2": ETA2["mbo"]}  # fmt: skip
THESIS_COUNTS = {"cbo": 15, "mbo": 7}  # participants per protocol in the thesis
# "fewer pushes shaped": the thesis gives no ratio, so shaped trials are asked for at most
# PUSH_RATIO of the unshaped pushes; the weight makes a ratio of 1 cost what a mean 16 %
# off does
PUSH_RATIO = 0.95
PUSH_WEIGHT = 10.0
# The search starts here: where a first search of this kind (reaction, threshold, lag
# share, patience, judgment, from the last fit's point; 21 points, J 0.059) ended, with the
# share who drive both legs at once, a guess of 0.25 until then, lowered to 0.1 after one
# hand try of 0.08 on CBO (seed 0: shaped 15.6 -> 17.3 s); the posts punish driving both at once
START = {"reaction_s": 1.0, "sway_deg": 0.245, "lag_known": 0.2195, "patience_s": 6.0,
         "judge_sd": 0.56, "together_p": 0.1}  # fmt: skip
# not searched: the spreads of the threshold and of the stop estimate's bias, as the last
# fit left them (the other fields keep Population's defaults)
FIXED = {"sway_logsd": 0.28, "stop_bias_sd": 0.0735}


def evaluate(pop: Population, seed: int, counts: dict[str, int] | None = None) -> dict:
    """The population on CBO and MBO with `counts` participants (the thesis' by default):
    the targets' statistics."""
    from app.infra.storage import Store
    from app.study.protocols import load_protocol, with_settings
    from app.study.runner import run_study

    out = {}
    with tempfile.TemporaryDirectory() as d:
        store = Store(d)
        for name in ("cbo", "mbo"):
            proto = with_settings(load_protocol(name, seed), practice_s=0.0)
            st = run_study(proto, (counts or THESIS_COUNTS)[name], seed, store, population=pop)
            c = st["conditions"]
            mean = lambda k, cond, c=c: c[cond][k]["mean"]  # noqa: E731
            out[name] = {"unshaped_s": mean("completion_time_s", "unshaped"),
                         "shaped_s": mean("completion_time_s", "shaped"),
                         "unshaped_pushes": mean("button_pushes", "unshaped"),
                         "shaped_pushes": mean("button_pushes", "shaped"),
                         "completed": st["completed"], "trials": st["trials"],
                         "F": (st.get("anova") or {}).get("F"),
                         "eta2": (st.get("anova") or {}).get("eta_squared")}  # fmt: skip
    cbo, mbo = out["cbo"], out["mbo"]
    got = {
        "cbo_unshaped_s": cbo["unshaped_s"],
        "cbo_shaped_s": cbo["shaped_s"],
        "mbo_cut": None if not mbo["unshaped_s"] else 1 - mbo["shaped_s"] / mbo["unshaped_s"],
        "cbo_eta2": cbo["eta2"],
        "mbo_eta2": mbo["eta2"],
        **{
            f"{n}_push_ratio": None
            if not r["unshaped_pushes"]
            else r["shaped_pushes"] / r["unshaped_pushes"]
            for n, r in out.items()
        },
    }
    return {"got": got, "objective": objective(got), "runs": out}


def objective(got: dict) -> float:
    if any(v is None for v in got.values()):
        return float("inf")
    return float(
        ((got["cbo_unshaped_s"] - 35.0) / 35.0) ** 2
        + ((got["cbo_shaped_s"] - 18.0) / 18.0) ** 2
        + (got["mbo_cut"] - 0.47) ** 2
        + (got["cbo_eta2"] - ETA2["cbo"]) ** 2
        + (got["mbo_eta2"] - ETA2["mbo"]) ** 2
        + PUSH_WEIGHT
        * sum(max(0.0, got[f"{n}_push_ratio"] - PUSH_RATIO) ** 2 for n in ("cbo", "mbo"))
    )


SEARCHED = tuple(START)
STEPS = (0.8, 1.25)  # the coordinate search's factors
SWEEPS = 2


def _point(args: tuple) -> dict:
    values, seed, counts = args
    return {**values, **evaluate(population_at(values), seed, counts)}


def population_at(values: dict) -> Population:
    """The population a search point stands for: the defaults, but for the searched."""
    return replace(Population(), **{**FIXED, **values})


def _key(values: dict) -> tuple:
    return tuple(round(values[k], 6) for k in SEARCHED)


def calibrate(
    seed: int = 0, counts: dict[str, int] | None = None, workers: int = 2, progress=None
) -> dict:
    """A coordinate search over SEARCHED from START (each factor in STEPS, SWEEPS
    times); returns what is stored."""
    counts = dict(counts or THESIS_COUNTS)
    tried: dict[tuple, dict] = {}

    def run(points: list[dict]) -> None:
        todo = [p for p in points if _key(p) not in tried]
        with ProcessPoolExecutor(workers, mp_context=get_context("spawn")) as pool:
            for res in pool.map(_point, [(p, seed, counts) for p in todo]):
                tried[_key(res)] = res
                if progress:
                    progress(len(tried), res)

    run([dict(START)])
    best = min(tried.values(), key=lambda t: t["objective"])
    for _ in range(SWEEPS):
        for k in SEARCHED:
            here = {q: best[q] for q in SEARCHED}
            cands = [{**here, k: round(here[k] * f, 4)} for f in STEPS]
            cands = [c for c in cands if k not in ("lag_known", "together_p") or c[k] <= 1.0]
            run(cands)
            best = min(tried.values(), key=lambda t: t["objective"])
    pop = population_at({k: best[k] for k in SEARCHED})
    shown = " ".join(f"--{n}-participants {c}" for n, c in counts.items())
    return {
        "population": pop.to_dict(),
        "achieved": best["got"],
        "objective": best["objective"],
        "targets": TARGETS,
        "provenance": {
            "command": f"dualhoist study calibrate --seed {seed} {shown}",
            "seed": seed,
            "participants": counts,
            "searched": list(SEARCHED),
            "start": START,
            "source": "Miller 2015 ch. 5 (SPEC sec. 6): CBO 35 s -> 18 s, F(1,118) = 173;"
            " MBO -47 %, F(1,54) = 27.73; fewer pushes shaped",
            "crane": "study-measured (plant/presets), the thesis' shapers; no practice",
        },
        "tried": sorted(tried.values(), key=lambda t: t["objective"]),
    }


def save(fit: dict) -> None:
    FIT_FILE.write_text(json.dumps(fit, indent=1, default=float) + "\n")
