"""A headless operator: drives a trial through the same pendant a person uses.

The policy is identical in both conditions: decide every `reaction_s`; move toward
the target; in hold-to-run, let go when the predicted stopping point (the drive's
braking distance plus the shaper's mean delay, learned like a person learns their
crane) reaches the target; before any correcting push, wait until the sway is below
`sway_deg`. Optional noise perturbs the release timing.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from app.live.runtime import Runtime
from app.study.trials import TrialMonitor

TICK_S = 0.02  # the monitor looks at the crane this often


@dataclass
class OperatorBot:
    reaction_s: float = 0.3
    sway_deg: float = 1.0
    noise_s: float = 0.0
    seed: int = 0
    max_trial_s: float = 240.0

    def __post_init__(self) -> None:
        self.rng = np.random.default_rng(self.seed)

    def run_trial(self, rt: Runtime, mon: TrialMonitor) -> dict:
        p = rt.pendant
        lim = rt.config.limits
        holding = 0
        t0 = rt.sim_time
        next_decision = t0 + self.reaction_s
        tx = 0.5 * (mon.target[0] + mon.target[1])
        tol = 0.3 * (mon.target[1] - mon.target[0])
        shaper = rt.shaper_sequence("bridge") if rt.shaper("bridge")["enabled"] else None
        delay = float(np.dot(shaper.times, shaper.amplitudes)) if shaper is not None else 0.0
        while mon.update() not in ("done", "aborted"):
            if rt.sim_time - t0 > self.max_trial_s:
                p.release(source="bot")
                mon.abort("bot gave up: time limit")
                break
            rt.advance(TICK_S)
            p.renew("bot")  # the bot's hold has a lease like any other driver's
            if rt.sim_time < next_decision:
                continue
            next_decision = rt.sim_time + self.reaction_s
            x = float(np.mean([m[0] for m in mon.marks()]))
            err = tx - x
            if holding:
                v = abs(rt.drive("bridge").commanded)
                # where it stops if released now, seen one reaction time late
                stop = v * v / (2 * lim.max_accel) + v * delay + v * self.reaction_s
                stop += self.rng.normal(0.0, self.noise_s) * v if self.noise_s else 0.0
                if holding * err <= stop:
                    p.release("bridge", source="bot")
                    holding = 0
                continue
            if not rt.axis_idle("bridge") or mon.sway_deg() > self.sway_deg or abs(err) <= tol:
                continue
            direction = 1 if err > 0 else -1
            p.press("bridge", direction, source="bot")  # in fixed-step mode: one push
            if p.mode == "hold":
                holding = direction
        p.release(source="bot")
        return mon.result or {}
