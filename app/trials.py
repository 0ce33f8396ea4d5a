"""One trial on the obstacle course: a state machine fed by the live runtime.

ready -> running (at first motion) -> done (both laser marks inside the target for
the settle time) or aborted. It records completion time (first motion to the moment
the marks entered the target for good), collisions (one per contact episode per
obstacle), button pushes in total and per button, max and final sway, the payload's
path length, and the pendant events of the trial. Finished trials go to the store
at once; the running one is in the store from its start, so a crash leaves a trace.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from plant.body import plate_outline
from plant.geometry import cable_angles, quat_to_matrix

from .collision import crane_hits_box
from .course import Course, inside
from .runtime import Runtime
from .storage import Store


@dataclass
class TrialSpec:
    distance: float  # bridge move, m
    shaped: bool
    payload_mass: float = 7.0
    practice: bool = False

    @property
    def setting(self) -> str:
        return "shaped" if self.shaped else "unshaped"


@dataclass
class TrialMonitor:
    rt: Runtime
    course: Course
    spec: TrialSpec
    number: int = 1
    participant: str = "anonymous"
    study_id: int | None = None
    store: Store | None = None
    state: str = "ready"
    trial_id: int | None = None
    t_created: float = 0.0
    t_start: float | None = None
    t_in: float | None = None  # when both marks last entered the target
    collisions: int = 0
    contacts: dict = field(default_factory=dict)
    max_sway_deg: float = 0.0
    path_length_m: float = 0.0
    result: dict | None = None
    notes: str = ""

    def __post_init__(self) -> None:
        self.t_created = self.rt.sim_time
        self.posts = self.course.posts(self.spec.distance)
        self.target = self.course.target(self.spec.distance)
        self._outline = plate_outline(self.rt.config)
        self._events_from = len(self.rt.pendant.events)
        self._last_xy: np.ndarray | None = None

    # -- geometry of the present state ----------------------------------------------------
    def _pose(self) -> tuple[np.ndarray, np.ndarray]:
        sim = self.rt.sim
        return sim.y[0:3].copy(), quat_to_matrix(sim.y[3:7])

    def marks(self) -> list[tuple[float, float]]:
        com, R = self._pose()
        b = self.rt.sim.eq.body
        return [tuple((com + R @ e)[:2]) for e in (b.end_1, b.end_2)]

    def sway_deg(self) -> float:
        sim, H = self.rt.sim, self.rt.config.suspension_height
        h1, h2 = sim.hooks()
        t1 = np.array([sim.dp[0], sim.dp[2], H])
        t2 = np.array([sim.dp[1], sim.dp[3], H])
        a = [*cable_angles(h1, t1), *cable_angles(h2, t2)]
        return float(np.degrees(max(abs(x) for x in a)))

    # -- the state machine ---------------------------------------------------------------
    def update(self) -> str:
        """Look at the crane now; advance the state. Returns the state."""
        if self.state in ("done", "aborted"):
            return self.state
        t = self.rt.sim_time
        moving = any(ch.servo.velocity != 0.0 for ch in self.rt.channels.values())
        if self.state == "ready":
            if not moving:
                return self.state
            self.state, self.t_start = "running", t
            if self.store is not None:
                self.trial_id = self.store.start_trial(self._row("running"))
        com, R = self._pose()
        xy = com[:2]
        if self._last_xy is not None:
            self.path_length_m += float(np.hypot(*(xy - self._last_xy)))
        self._last_xy = xy
        self.max_sway_deg = max(self.max_sway_deg, self.sway_deg())
        self._check_contacts(com, R)
        if all(inside(m, self.target) for m in self.marks()):
            if self.t_in is None:
                self.t_in = t
            elif t - self.t_in >= self.course.settle_s and not moving:
                self._finish("done")
        else:
            self.t_in = None
        if self.rt.fault or self.rt.sim.status != "ok":
            self._finish("aborted", reason=self.rt.fault or "fault")
        return self.state

    def _check_contacts(self, com: np.ndarray, R: np.ndarray) -> None:
        sim, H = self.rt.sim, self.rt.config.suspension_height
        plate = [com + R @ v for v in self._outline]
        h1, h2 = sim.hooks()
        tops = [np.array([sim.dp[0], sim.dp[2], H]), np.array([sim.dp[1], sim.dp[3], H])]
        for i, box in enumerate(self.posts):
            hit = crane_hits_box(plate, [h1, h2], tops, box)
            if hit and not self.contacts.get(i):
                self.collisions += 1
                self.rt.pendant._log("trial", "collision", detail=f"obstacle {i + 1}")
            self.contacts[i] = hit

    def abort(self, reason: str = "aborted by the experimenter") -> None:
        if self.state in ("done", "aborted"):
            return
        if self.state == "ready" and self.store is not None:
            self.trial_id = self.store.start_trial(self._row("running"))
        self._finish("aborted", reason=reason)

    def _row(self, status: str) -> dict:
        return {
            "study_id": self.study_id,
            "participant_id": self.participant,
            "number": self.number,
            "practice": int(self.spec.practice),
            "status": status,
            "started": time.time(),
            "setting": self.spec.setting,
            "pendant_mode": self.rt.pendant.mode,
            "distance_m": self.spec.distance,
            "payload_mass": self.rt.config.payload_mass,
        }

    def events(self) -> list[dict]:
        return [e.to_dict() for e in self.rt.pendant.events[self._events_from :]]

    def _finish(self, status: str, reason: str = "") -> None:
        self.state = status
        evs = self.events()
        pushes = [e for e in evs if e["action"] in ("press", "step")]
        per_button: dict[str, int] = {}
        for e in pushes:
            key = f"{e['axis']}{e['direction']:+d}"
            per_button[key] = per_button.get(key, 0) + 1
        done = status == "done"
        self.result = {
            "status": status,
            "completion_time_s": (self.t_in - self.t_start)
            if done and self.t_start is not None
            else None,
            "collisions": self.collisions,
            "button_pushes": len(pushes),
            "max_sway_deg": self.max_sway_deg,
            "final_sway_deg": self.sway_deg(),
            "path_length_m": self.path_length_m,
            "details": {
                "per_button": per_button,
                "shapers": {a: self.rt.shaper(a) for a in ("bridge", "trolley")},
                "shaping": dict(self.rt.shaping),
                "config": self.rt.config.to_dict(),
                "target": list(self.target),
                "reason": reason,
                "notes": self.notes,
            },
        }
        if self.store is not None:
            if self.trial_id is None:
                self.trial_id = self.store.start_trial(self._row("running"))
            self.store.finish_trial(self.trial_id, self.result, evs)
