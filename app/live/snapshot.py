"""The live crane's state at one instant: one typed, immutable value, serialized once.

The owner builds one per publish (30 Hz) and one for every `state()` read (so a read
after a write sees it); REST, the websocket stream, the scene and the panels read the
same types. Its JSON text is made once and shared by every client. The history of the
live plots is one declared column table (HISTORY_COLUMNS), shared by writer and readers.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass
from functools import cached_property

Vec3 = tuple[float, float, float]


@dataclass(frozen=True)
class AxisState:
    """One drive channel."""

    position: float  # m (a hoist's is its cable length)
    velocity: float  # m/s
    shaping: bool | None  # None while a blind trial hides it
    stop_at: float | None  # where it stops if let go now; None during trials
    steps_waiting: int  # fixed steps queued behind the one running (at most 1)


@dataclass(frozen=True)
class ShaperState:
    """One pendant axis' shaper (every field None while a blind trial hides it)."""

    spec: str | None
    enabled: bool | None
    follow: bool | None
    n_impulses: int | None
    duration_s: float | None


@dataclass(frozen=True)
class PendantState:
    mode: str  # hold / step
    estop: bool
    held: tuple[str, ...]  # "bridge+1", ...
    step_x: float  # m
    step_y: float  # m
    step_z: float  # m, hoists
    button_pushes: int
    counts: dict  # "press:bridge+1" -> n, ..., "total"
    events: int  # log entries ever written
    sources: tuple[str, ...]  # who holds something now ("rest", "ws:3", "viser:1", ...)


@dataclass(frozen=True)
class Hooks:
    hook1: Vec3
    hook2: Vec3


@dataclass(frozen=True)
class Trolleys:
    """The cable tops."""

    trolley1: Vec3
    trolley2: Vec3


@dataclass(frozen=True)
class Payload:
    com: Vec3
    quat: tuple[float, float, float, float]  # w, x, y, z


@dataclass(frozen=True)
class Snapshot:
    time: float  # simulated, s
    status: str  # ok, slack_cable, numerical_fault, ...
    paused: bool
    time_scale: float
    axes: dict[str, AxisState]  # channel -> state
    shapers: dict[str, ShaperState]  # bridge / trolley / hoist
    hooks: Hooks
    trolleys: Trolleys
    payload: Payload
    laser: tuple[tuple[float, float], tuple[float, float]]  # the two floor marks, m
    angles_deg: dict[str, float]  # phi_1, phi_2, theta_1, theta_2, beta, gamma, psi
    tensions_n: tuple[float, float]
    constraint_drift_m: float
    pendant: PendantState
    estop: bool
    modes_hz: tuple[float, ...]
    trial: str | None  # loaded / running / done / aborted, None without a trial
    blind: bool

    def __getitem__(self, key: str) -> object:
        """Top-level fields by name, as the JSON reads them."""
        return getattr(self, key)

    @cached_property
    def _dict(self) -> dict:
        return asdict(self)

    def to_dict(self) -> dict:
        """The snapshot as plain JSON-ready values (shared: do not modify)."""
        return self._dict

    @cached_property
    def json(self) -> str:
        """The JSON text, made once for every REST and websocket reader."""
        return json.dumps(self._dict)


# The live record, one row per snapshot: its writer (the owner) and its readers (the
# Drive tab's plots, CSV export, tests) index it by these names only.
HISTORY_COLUMNS = (
    "t",
    "phi_1_deg",
    "phi_2_deg",
    "theta_1_deg",
    "theta_2_deg",
    "bridge_v",
    "trolley_1_v",
    "trolley_2_v",
    "hoist_1_v",
    "hoist_2_v",
)
COLUMN = {name: i for i, name in enumerate(HISTORY_COLUMNS)}


def history_row(snap: Snapshot, channels: tuple[str, ...]) -> tuple[float, ...]:
    """The HISTORY_COLUMNS row of one snapshot."""
    a = snap.angles_deg
    return (
        snap.time,
        a["phi_1"],
        a["phi_2"],
        a["theta_1"],
        a["theta_2"],
        *[snap.axes[k].velocity for k in channels],
    )
