"""The live crane's state at one instant: one typed, immutable value, serialized once.

The physics thread builds one per publish (30 Hz); REST, the websocket stream, the
scene and the panels read the same object. Its JSON text is made once and shared by
every client; `snap["axes"]` reads a field as the dict form does.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass
from functools import cached_property


@dataclass(frozen=True)
class Snapshot:
    time: float  # simulated, s
    status: str  # ok, slack_cable, numerical_fault, ...
    paused: bool
    time_scale: float
    axes: dict  # channel -> {position m, velocity m/s, shaping (None while blind)}
    hooks: dict  # hook1 / hook2 -> [x, y, z] m
    trolleys: dict  # trolley1 / trolley2 -> [x, y, z] m (cable tops)
    payload: dict  # com [x, y, z] m, quat [w, x, y, z]
    laser: list  # the two floor marks [[x, y], [x, y]] m
    angles_deg: dict  # phi_1, phi_2, theta_1, theta_2, beta, gamma, psi
    tensions_n: list
    constraint_drift_m: float
    pendant: dict
    estop: bool
    modes_hz: list

    def __getitem__(self, key: str) -> object:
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
