"""A human-like operator: drives a trial through the same pendant a person uses.

What it does, as a person at a pendant would:
- drives both legs of the L: the trolley leg, then the bridge leg once the trolley has
  stopped on the line and the sway has settled (or, for some people, both at once);
- decides once per reaction time (each decision comes that late);
- does not see sway below its perception threshold, and waits for sway above it to die
  down before starting a leg or a corrective push (the final positioning);
- lets go of a held button when it believes the load will stop on target: its estimate
  of the stopping distance (braking, the part of a shaped drive's lag it has learned,
  its own reaction) is off by a personal bias and a push-to-push error;
- makes corrective pushes until the load is inside the target;
- waits for sway it can see only so long: past its patience it acts anyway, aiming at
  where it judges the swinging load's middle to be, a judgment off by a share of the
  swing it sees (a standing load is judged true);
- on a fixed-step pendant, counts the steps a leg needs from its estimate of the
  distance (off by the same personal bias), pushes them, and when the load has come to
  rest where it can see the marks will miss the target, plans again: a correction;
- if it is a rapid pusher (a trait, as the thesis' MBO subject 5 was), pushes in quick
  taps: a fixed-step plan's pushes TAP_S apart, and in hold-to-run short jogs of TAP_S
  instead of one long hold.
Each virtual participant draws its traits from a `Population` (seeded), so participants
differ. The population's parameters come from `dualhoist study calibrate`, which fits
them to the thesis' human figures; the fit is stored with its provenance
(app/study/operators.json).

What it does not: learn within a study, tire, chase the swing to damp it, or look at
anything but the sway angle and the laser marks.
"""

from __future__ import annotations

import json
from collections import deque
from dataclasses import asdict, dataclass, fields, replace
from pathlib import Path

import numpy as np

from app.live.runtime import Runtime
from app.study.trials import ENDED, TrialMonitor

TICK_S = 0.02  # the monitor looks at the crane this often
# A rapid pusher's taps: a hand tapping a pendant button goes at 3-5 taps a second
# (finger tapping runs at 5-7 Hz at most); pushes TAP_S apart are well under the
# ordinary operator's reaction-paced pushes, which come no faster than RAPID_BELOW_S.
TAP_S = 0.25
RAPID_BELOW_S = 0.4
RAPID_P = 1 / 7  # one rapid pusher among the thesis' 7 MBO operators (Miller 2015 ch. 5)
# A person judges where a swinging load is by the middle of its swing, over about one
# swing (the study crane's bridge swing is 2.6 s at 0.39 Hz), not by where the marks are
# at one instant: corrections aim from that, so sway too small to see is not chased.
SWING_S = 2.5
LOOK_EVERY = 5  # ticks between the looks that middle is taken from
FIT_FILE = Path(__file__).with_name("operators.json")  # written by `study calibrate`


@dataclass(frozen=True)
class Traits:
    """One participant."""

    reaction_s: float = 0.45  # from seeing to acting
    sway_deg: float = 1.5  # perception threshold: smaller sway is not seen
    stop_bias: float = 0.0  # relative error of the stop estimate (+: expects a longer stop)
    stop_sd: float = 0.1  # its push-to-push spread
    lag_known: float = 0.7  # the share of a shaped drive's lag allowed for
    together: bool = False  # drives the trolley and bridge legs at once
    rapid: bool = False  # pushes in quick repeated taps (TAP_S apart)
    patience_s: float = 1e9  # how long it waits out sway it sees before acting (1e9: always)
    judge_sd: float = 0.0  # error of a swinging load's judged middle, per unit of its swing


@dataclass(frozen=True)
class Population:
    """Distributions the participants' traits are drawn from."""

    reaction_s: float = 0.45  # median (lognormal, log-sd below)
    reaction_logsd: float = 0.25
    sway_deg: float = 1.5  # median (lognormal)
    sway_logsd: float = 0.4
    stop_bias: float = 0.0  # mean (normal)
    stop_bias_sd: float = 0.15
    stop_sd: float = 0.1
    lag_known: float = 0.7  # mean, clipped to 0-1 (normal, sd below)
    lag_known_sd: float = 0.2
    together_p: float = 0.25  # share who drive both legs at once
    rapid_p: float = RAPID_P  # share of rapid pushers
    patience_s: float = 12.0  # median (lognormal)
    patience_logsd: float = 0.6
    judge_sd: float = 0.3  # the same for everyone

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if not np.isfinite(v) or (v < 0 and f.name != "stop_bias"):
                raise ValueError(f"{f.name}: must be a finite number >= 0")
        if (
            min(self.reaction_s, self.sway_deg, self.patience_s) <= 0
            or max(self.together_p, self.rapid_p) > 1
        ):
            raise ValueError(
                "reaction_s, sway_deg and patience_s must be > 0, together_p and rapid_p within 0-1"
            )

    def draw(self, rng: np.random.Generator) -> Traits:
        return Traits(
            reaction_s=float(self.reaction_s * np.exp(rng.normal(0, self.reaction_logsd))),
            sway_deg=float(self.sway_deg * np.exp(rng.normal(0, self.sway_logsd))),
            stop_bias=float(rng.normal(self.stop_bias, self.stop_bias_sd)),
            stop_sd=self.stop_sd,
            lag_known=float(np.clip(rng.normal(self.lag_known, self.lag_known_sd), 0, 1)),
            together=bool(rng.random() < self.together_p),
            # drawn last: the other traits of a seed stay what they were before this one
            rapid=bool(rng.random() < self.rapid_p),
            patience_s=float(self.patience_s * np.exp(rng.normal(0, self.patience_logsd))),
            judge_sd=self.judge_sd,
        )

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def calibrated(cls) -> Population:
        """The stored fit (see `dualhoist study calibrate`), or the defaults before one."""
        if not FIT_FILE.exists():
            return cls()
        return replace(cls(), **json.loads(FIT_FILE.read_text())["population"])


def press_time(d: float, v_max: float, a: float) -> float:
    """How long a press covers d m: a t^2 while it never reaches full speed (t < v_max / a:
    a t^2 / 2 speeding up, as much braking), v_max t once it does (the two ramps' halves
    make up the cruise they cut short)."""
    return float(np.sqrt(d / a)) if d < v_max * v_max / a else d / v_max


def judged_middle(looks, z: dict[str, float], judge_sd: float) -> dict[str, float]:
    """Where a person judges a swinging load swings about, from its looks over one swing:
    their mean, off by z judge_sd times half the swing's range (0 for a standing load)."""
    out = {}
    for a in z:
        v = [h[a] for h in looks]
        out[a] = float(np.mean(v)) + z[a] * judge_sd * 0.5 * (max(v) - min(v))
    return out


def full_stop_m(rt: Runtime) -> float:
    """v_max^2 / a: a move shorter than this never reaches full speed."""
    lim = rt.config.limits
    return lim.max_velocity**2 / lim.max_accel


class OperatorBot:
    """One participant at the pendant (traits), with its own push-to-push noise."""

    def __init__(self, traits: Traits | None = None, seed: int = 0,
                 max_trial_s: float = 240.0) -> None:  # fmt: skip
        self.traits = traits or Traits()
        self.seed = seed
        self.rng = np.random.default_rng(seed)
        self.max_trial_s = max_trial_s
        self._looks: deque = deque()  # the marks' middle, looked at over the last swing
        self._pushed: dict[str, int] = {}
        self.judge_rng = np.random.default_rng([seed, 7])

    def reseed(self, *key: int) -> None:
        """Push-to-push noise of its own for one trial (key: which trial), so practice
        before it (however long) does not change the recorded trials' draws."""
        self.rng = np.random.default_rng([self.seed, *key])
        # judgments draw from a stream of their own: a judge_sd of 0 leaves every other
        # draw of the trial as it was
        self.judge_rng = np.random.default_rng([self.seed, *key, 7])

    def run_trial(self, rt: Runtime, mon: TrialMonitor) -> dict:
        tr, mode = self.traits, rt.pendant_state().mode
        a_max = rt.config.limits.max_accel
        x0, x1, y0, y1 = mon.target
        goal = {"bridge": 0.5 * (x0 + x1), "trolley": 0.5 * (y0 + y1)}
        m = mon.marks()
        spread_y = abs(m[0][1] - m[1][1])  # the marks' own span across the target
        tol = {"bridge": 0.25 * (x1 - x0), "trolley": 0.25 * max(y1 - y0 - spread_y, 0.02)}
        lag = {a: self._lag(rt, a) for a in ("bridge", "trolley")}
        near = full_stop_m(rt)  # closer than a full-speed stop: a correction
        holding = {"bridge": 0, "trolley": 0}
        held_since = {"bridge": 0.0, "trolley": 0.0}
        tap_until: dict[str, float | None] = {"bridge": None, "trolley": None}
        planned = {"bridge": 0, "trolley": 0}  # fixed-step pushes still to make
        pushed = self._pushed = {"bridge": 0, "trolley": 0}  # pushes made this trial
        plan_dir = {"bridge": 0, "trolley": 0}
        t0 = rt.sim_time
        next_decision = t0 + self._reaction()
        looks = self._looks = deque(maxlen=int(SWING_S / (LOOK_EVERY * TICK_S)))
        ticks = 0
        judge_z = {a: 0.0 for a in goal}  # this watch's misjudgment, in units of judge_sd
        waiting_since: float | None = None  # since when it has waited out seen sway
        # each push made out of patience doubles the next wait: a person whose hasty
        # correction only swung the load again waits longer before the next one
        impatient = 0
        while mon.update() not in ENDED:
            if rt.sim_time - t0 > self.max_trial_s:
                rt.release(source="bot")
                mon.abort("bot gave up: time limit")
                break
            rt.advance(TICK_S, publish=False)
            rt.renew("bot")  # the bot's hold has a lease like any other driver's
            ticks += 1
            if rt.moving():  # the middle of a swing is judged with the crane standing
                looks.clear()
            elif ticks % LOOK_EVERY == 0:
                if not looks:  # a new watch: a judgment of its own
                    judge_z = {a: float(self.judge_rng.normal()) for a in goal}
                looks.append(self._centre(mon.marks()))
            for axis, until in tap_until.items():  # a planned tap ends on the hand's own time
                if until is not None and rt.sim_time >= until:
                    rt.release(axis, source="bot")
                    holding[axis], tap_until[axis] = 0, None
            if rt.sim_time < next_decision:
                continue
            here = self._centre(mon.marks())  # where the load is now (a hold lets go by it)
            err = {a: goal[a] - here[a] for a in goal}
            # A correction near the target aims by where the load swings about, watched
            # over a whole swing with the crane standing (until then, none); a leg's first
            # push, and any push while the target is still far, by where the load is.
            watched = len(looks) == looks.maxlen
            seen = mon.sway_deg() > tr.sway_deg
            # the middle of a swing it sees is misjudged; a swing too small to see is not
            k = tr.judge_sd if seen else 0.0
            middle = judged_middle(looks, judge_z, k) if watched else dict(here)
            far = {a: abs(err[a]) > near + tol[a] for a in goal}
            aim = {a: goal[a] - middle[a] if pushed[a] == 0 or watched or far[a] else 0.0
                   for a in goal}  # fmt: skip
            if not seen or rt.moving():
                waiting_since = None
            elif waiting_since is None:
                waiting_since = rt.sim_time
            # out of patience, it acts on what it judges, sway or not
            hasty = waiting_since is not None and (
                rt.sim_time - waiting_since >= tr.patience_s * 2**impatient
            )
            seen_sway = seen and not hasty  # the sway it waits out
            pushes_before = sum(pushed.values())
            for axis in ("trolley", "bridge"):
                if mode == "step":
                    self._step_leg(rt, axis, aim, tol, planned, plan_dir, seen_sway)
                    continue
                if holding[axis]:
                    if tr.rapid and rt.sim_time - held_since[axis] >= TAP_S - 1e-9:
                        rt.release(axis, source="bot")  # a jog: short taps, not a hold
                        holding[axis] = 0
                        continue
                    v = abs(rt.drive("bridge" if axis == "bridge" else "trolley_1").commanded)
                    stop = v * v / (2 * a_max) + v * tr.lag_known * lag[axis] + v * tr.reaction_s
                    stop *= 1 + tr.stop_bias + self.rng.normal(0, tr.stop_sd)
                    if holding[axis] * err[axis] <= stop:
                        rt.release(axis, source="bot")
                        holding[axis] = 0
                    continue
                if (axis == "bridge" and not pushed["bridge"]
                        and not self._bridge_ready(rt, aim, tol, seen_sway)):  # fmt: skip
                    continue  # (the leg waits to start; once begun, it goes on)
                # sway it can see is waited out before a leg starts or a correction; a
                # tapping hand keeps going on the way, while the target is still far
                underway = tr.rapid and far[axis] and pushed[axis] > 0
                if abs(aim[axis]) <= tol[axis] or (seen_sway and not underway):
                    continue
                if not rt.axis_idle(axis) and not tr.rapid:
                    continue  # (a jogger taps again while the load still moves)
                direction = 1 if aim[axis] > 0 else -1
                rt.press(axis, direction, source="bot")
                pushed[axis] += 1
                holding[axis], held_since[axis] = direction, rt.sim_time
                tap_until[axis] = self._tap(rt, abs(aim[axis]))
                looks.clear()  # the load will move: the old swing's middle no longer holds
            if hasty and sum(pushed.values()) > pushes_before:
                impatient += 1
            # a rapid pusher taps on while it has pushes to make or the load still moves
            quick = tr.rapid and (any(planned.values()) or any(holding.values()) or rt.moving())
            next_decision = rt.sim_time + (TAP_S if quick else self._reaction())
        rt.release(source="bot")
        return mon.result or {}

    def _step_leg(self, rt: Runtime, axis: str, err: dict, tol: dict, planned: dict,
                  plan_dir: dict, seen_sway: bool) -> None:  # fmt: skip
        """One decision on a fixed-step leg: push the plan's next step, or, with the axis
        at rest, the sway it can see settled and the marks short of (or past) the target,
        plan the steps the rest needs from its biased estimate: a correction."""
        if planned[axis]:
            if rt.step_refusal(axis, plan_dir[axis]) is None:  # one step waits at most
                rt.press(axis, plan_dir[axis], source="bot")
                planned[axis] -= 1
                self._pushed[axis] += 1
            return
        if axis == "bridge" and not self._bridge_ready(rt, err, tol, seen_sway):
            return
        if abs(err[axis]) <= tol[axis] or not rt.axis_idle(axis) or seen_sway:
            return
        ps = rt.pendant_state()
        step = ps.step_x if axis == "bridge" else ps.step_y
        seen = abs(err[axis]) * (
            1 + self.traits.stop_bias + self.rng.normal(0, self.traits.stop_sd)
        )
        planned[axis] = max(1, round(seen / step))
        plan_dir[axis] = 1 if err[axis] > 0 else -1
        rt.press(axis, plan_dir[axis], source="bot")
        planned[axis] -= 1
        self._pushed[axis] += 1
        self._looks.clear()  # the load will move: the old swing's middle no longer holds

    @staticmethod
    def _centre(m) -> dict[str, float]:
        """The two laser marks' middle: the load's place on the floor."""
        return {"bridge": 0.5 * (m[0][0] + m[1][0]), "trolley": 0.5 * (m[0][1] + m[1][1])}

    def _tap(self, rt: Runtime, distance: float) -> float | None:
        """When a short press ends, timed by hand; None for a move watched to its end.
        A press shorter than the hand's reaction cannot be ended by sight (the next look
        comes too late), so a person times it: held for press_time of its biased estimate
        of the distance."""
        lim = rt.config.limits
        seen = distance * max(
            0.1, 1 + self.traits.stop_bias + self.rng.normal(0, self.traits.stop_sd)
        )
        t = press_time(seen, lim.max_velocity, lim.max_accel)
        if seen >= full_stop_m(rt) and t > self.traits.reaction_s:
            return None
        return rt.sim_time + t

    def _bridge_ready(self, rt: Runtime, err: dict, tol: dict, seen_sway: bool) -> bool:
        """In turn: the bridge leg waits for the trolley to stand on the line, the sway
        settled; together: it starts with the trolley."""
        if self.traits.together:
            return True
        return abs(err["trolley"]) <= tol["trolley"] and rt.axis_idle("trolley") and not seen_sway

    def _reaction(self) -> float:
        return self.traits.reaction_s * float(np.exp(self.rng.normal(0, 0.15)))

    @staticmethod
    def _lag(rt: Runtime, axis: str) -> float:
        """The shaped drive's mean delay (sum t_i A_i): how much later it stops."""
        if not rt.shaper(axis)["enabled"]:
            return 0.0
        seq = rt.shaper_sequence(axis)
        return float(np.dot(seq.times, seq.amplitudes))
