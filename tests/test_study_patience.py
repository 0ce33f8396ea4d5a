"""Operators who time short presses, run out of patience with sway they see, and misjudge
where a swinging load swings about (app/study/bot.py)."""

from __future__ import annotations

import numpy as np
import pytest

from app.live.runtime import Runtime
from app.study.bot import OperatorBot, Traits, judged_middle, press_time
from app.study.course import Course
from app.study.protocols import default_shapers, study_config
from app.study.trials import TrialMonitor, TrialSpec


def crane() -> tuple[Runtime, Course]:
    course = Course(leg_y=1.2)
    cfg = study_config().replace(start_x=course.start_x, start_y=course.start_y)
    return Runtime(cfg, rate_hz=200), course


@pytest.mark.parametrize("d", [0.04, 0.2, 0.5])
def test_a_press_of_press_time_covers_its_distance(d):
    """The drive's own ramps, independently: a press of t s (released, then braked to
    rest) covers a t^2 below full speed and v_max t once it cruises. (At 200 Hz.)"""
    rt, _ = crane()
    lim = rt.config.limits
    t = press_time(d, lim.max_velocity, lim.max_accel)
    want = lim.max_accel * t * t if t < lim.max_velocity / lim.max_accel else lim.max_velocity * t
    assert want == pytest.approx(d, rel=1e-12)
    rt.set_shaper("bridge", None, None, False)
    y0 = rt.drive("bridge").position
    rt.press("bridge", 1, source="bot")
    rt.advance(t, publish=False)
    rt.release("bridge", source="bot")
    rt.advance(3.0, publish=False)
    # within what two 5 ms physics steps of the press's length make (d' = 2 a t or v_max)
    slope = 2 * lim.max_accel * t if t < lim.max_velocity / lim.max_accel else lim.max_velocity
    assert rt.drive("bridge").position - y0 == pytest.approx(d, abs=slope * 2 * 0.005)


def test_the_judged_middle_of_a_swing_is_off_by_its_share_of_the_swing():
    """Looks at a load swinging a sin(w t) about c over one whole swing: their mean is c
    and their half-range a, so the judgment is c + z judge_sd a."""
    t = np.linspace(0, 2.5, 26)[:-1]
    c, a, z, k = 0.3, 0.12, -1.7, 0.5
    looks = [{"bridge": c + a * np.sin(2 * np.pi * t_ / 2.5), "trolley": 1.0} for t_ in t]
    got = judged_middle(looks, {"bridge": z, "trolley": z}, k)
    assert got["bridge"] == pytest.approx(c + z * k * a, abs=1e-3)
    assert got["trolley"] == pytest.approx(1.0, abs=1e-12)  # a standing load: judged true
    assert judged_middle(looks, {"bridge": z, "trolley": z}, 0.0)["bridge"] == pytest.approx(c)


def presses_with_sway(traits: Traits, seed: int, shaped: bool = False) -> tuple[dict, list]:
    """A hold-to-run trial; every bot press with the sway angle when it came (the largest
    rope angle, as an operator sees it) and when the press before it was let go."""
    rt, course = crane()
    if shaped:
        for axis, (seq, spec) in default_shapers("cbo", rt.config).items():
            rt.set_shaper(axis, seq, spec, True)
    else:
        for axis in ("bridge", "trolley"):
            rt.set_shaper(axis, None, None, False)
    mon = TrialMonitor(rt, course, TrialSpec(1.5, shaped))
    seen: list[dict] = []
    last_release = [0.0]

    def watch(e) -> None:
        if e.source != "bot":
            return
        if e.action == "release":
            last_release[0] = e.sim_time
        if e.action == "press":
            a = rt.pose().angles
            sway = float(
                np.degrees(max(abs(a[k]) for k in ("theta_1", "theta_2", "phi_1", "phi_2")))
            )
            seen.append(
                {"t": e.sim_time, "sway": sway, "since_release": e.sim_time - last_release[0]}
            )

    rt.subscribe_pendant(watch)
    res = OperatorBot(traits, seed=seed).run_trial(rt, mon)
    return res, seen


def test_past_its_patience_an_operator_acts_with_the_sway_still_seen_and_waits_longer_each_time():
    """Sees all sway (0.05 deg) and overshoots (its stops 20 % long): a patient one
    presses only once the sway has died below that; one with 4 s of patience presses with
    it still seen, the k-th such press at least 4 x 2^k s after the press before it let
    go (each hasty push doubles the wait)."""
    calm = dict(reaction_s=0.6, sway_deg=0.05, stop_sd=0.05, stop_bias=0.2, judge_sd=0.0)
    res, seen = presses_with_sway(Traits(**calm), seed=1)
    assert res["status"] == "done"
    assert all(p["sway"] <= 0.05 for p in seen[1:])  # (the first press: the crane at rest)
    res, seen = presses_with_sway(Traits(patience_s=4.0, **calm), seed=1)
    assert res["status"] == "done"
    hasty = [p for p in seen[1:] if p["sway"] > 0.05]
    assert len(hasty) >= 3
    for k, p in enumerate(hasty):
        assert p["since_release"] >= 4.0 * 2**k


def test_a_misjudged_swing_costs_pushes_only_where_there_is_sway_to_misjudge():
    """An impatient operator who misjudges a swinging load's middle by its whole swing
    pushes more than one who judges it true, unshaped; shaped there is little sway to
    misjudge, and the two push alike."""
    base = dict(reaction_s=0.6, sway_deg=0.3, stop_sd=0.05, patience_s=3.0)
    pushes = {}
    for shaped in (False, True):
        for judge in (0.0, 1.0):
            n = [len(presses_with_sway(Traits(judge_sd=judge, **base), s, shaped)[1])
                 for s in range(4)]  # fmt: skip
            pushes[shaped, judge] = sum(n)
    assert pushes[False, 1.0] > pushes[False, 0.0]
    assert pushes[True, 1.0] == pushes[True, 0.0]


def test_a_slow_hand_times_a_short_correction_instead_of_watching_it():
    """A 1.2 s reaction: a watched press would last at least one reaction (the next look
    lets go), so a correction shorter than that is timed: every press after a leg's first
    is let go sooner than a reaction."""
    rt, course = crane()
    for axis in ("bridge", "trolley"):
        rt.set_shaper(axis, None, None, False)
    mon = TrialMonitor(rt, course, TrialSpec(1.5, False))
    res = OperatorBot(Traits(reaction_s=1.2, sway_deg=0.5), seed=4).run_trial(rt, mon)
    assert res["status"] == "done"
    log = [e for e in rt.pendant_log() if e.source == "bot" and e.action in ("press", "release")]
    for axis in ("bridge", "trolley"):
        ev = [e for e in log if e.axis == axis]
        held = [b.sim_time - a.sim_time for a, b in zip(ev, ev[1:])
                if a.action == "press" and b.action == "release"]  # fmt: skip
        assert held and held[0] > 1.2  # the leg itself is watched to its end
        assert all(h < 1.2 for h in held[1:])
