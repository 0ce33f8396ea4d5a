"""Which OPC UA node is which, for a crane behind OPC UA (`serve --plant`): a small JSON
file for a real PLC's names, checked whole before anything connects. The default is
the virtual PLC's (app.opcua.names)."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

from app.opcua.names import ANGLES, DEVICES, NAMESPACE_URI, angle_node

CHANNELS = tuple(ch for ch, _ in DEVICES.values())
_KEYS = {"namespace", "setpoints", "accels", "positions", "speeds", "angles", "cable_lengths",
         "watchdog", "body_state", "reset", "hoist_lowering_positive"}  # fmt: skip


@dataclass(frozen=True)
class NodeMap:
    """NodeId strings in `namespace` (a URI); every channel needs a setpoint, a position
    and a speed. accels: optional, every channel's commanded acceleration beside its
    speed, so a drive ramps on between two late setpoints; angles: any of ANGLES
    (missing ones read 0); body_state: the payload body's 13-vector (position,
    quaternion w x y z, rates), which only a simulated crane has; watchdog: a counter
    we change every exchange; reset: a method on its parent object that clears the
    PLC's latched stop."""

    namespace: str = NAMESPACE_URI
    setpoints: dict[str, str] = field(default_factory=dict)
    accels: dict[str, str] = field(default_factory=dict)  # acceleration feed-forward, m/s^2
    positions: dict[str, str] = field(default_factory=dict)
    speeds: dict[str, str] = field(default_factory=dict)
    angles: dict[str, str] = field(default_factory=dict)
    cable_lengths: str | None = None
    watchdog: str | None = None
    body_state: str | None = None
    reset: str | None = None
    hoist_lowering_positive: bool = True  # the PLC's hoist speed sign: + lowers (ours)

    def reads(self) -> list[str]:
        """Every node read each exchange, in a fixed order."""
        out = [self.positions[c] for c in CHANNELS] + [self.speeds[c] for c in CHANNELS]
        out += list(self.angles.values())
        return out + [n for n in (self.cable_lengths, self.body_state) if n]


def virtual_plc_map() -> NodeMap:
    """The shipped default: the names `dualhoist virtual-plc` serves."""
    dev = {ch: d for d, (ch, _) in DEVICES.items()}
    return NodeMap(
        setpoints={c: f"{dev[c]}.SpeedSetpoint" for c in CHANNELS},
        accels={c: f"{dev[c]}.AccelSetpoint" for c in CHANNELS},
        positions={c: f"{dev[c]}.ActualPosition" for c in CHANNELS},
        speeds={c: f"{dev[c]}.ActualSpeed" for c in CHANNELS},
        angles={a: angle_node(a) for a in ANGLES},
        cable_lengths="Load.CableLengths",
        watchdog="Watchdog.Counter",
        body_state="Plant.BodyState",
        reset="PLC.Reset",
    )


def map_json(m: NodeMap) -> str:
    """The mapping as the JSON file load_map reads (a template for a real PLC's names)."""
    out = {"namespace": m.namespace, "setpoints": m.setpoints, "accels": m.accels,
           "positions": m.positions, "speeds": m.speeds, "angles": m.angles}  # fmt: skip
    for key in ("cable_lengths", "watchdog", "body_state", "reset"):
        if getattr(m, key) is not None:
            out[key] = getattr(m, key)
    out["hoist_lowering_positive"] = m.hoist_lowering_positive
    return json.dumps(out, indent=2)


def load_map(path: str | Path | None) -> NodeMap:
    """A mapping file (JSON) or the default; ValueError names the bad field in one line."""
    if path is None:
        return virtual_plc_map()
    where = f"--plant-map {path}"
    try:
        raw = json.loads(Path(path).read_text())
    except OSError as exc:
        raise ValueError(f"{where}: {exc.strerror}") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise ValueError(f"{where}: not JSON ({exc})") from None
    if not isinstance(raw, dict):
        raise ValueError(f"{where}: a JSON object of node names is expected")
    unknown = sorted(set(raw) - _KEYS)
    if unknown:
        fields = ", ".join(sorted(_KEYS))
        raise ValueError(f"{where}: unknown field {unknown[0]!r} (fields: {fields})")
    for key in ("setpoints", "positions", "speeds"):
        given = raw.get(key)
        if not isinstance(given, dict) or set(given) != set(CHANNELS):
            raise ValueError(f"{where}: {key} must name a node for each of {', '.join(CHANNELS)}")
    accels = raw.get("accels", {})
    if not isinstance(accels, dict) or (accels and set(accels) != set(CHANNELS)):
        raise ValueError(f"{where}: accels, if given, must name a node for each of "
                         f"{', '.join(CHANNELS)}")  # fmt: skip
    angles = raw.get("angles", {})
    if not isinstance(angles, dict) or not set(angles) <= set(ANGLES):
        raise ValueError(f"{where}: angles may name {', '.join(ANGLES)} only")
    singles = ("cable_lengths", "watchdog", "body_state", "reset", "namespace")
    names = [
        *raw["setpoints"].values(),
        *raw["positions"].values(),
        *raw["speeds"].values(),
        *accels.values(),
        *angles.values(),
        *(raw[k] for k in singles if k in raw),
    ]
    bad = next((n for n in names if not isinstance(n, str) or not n.strip() or len(n) > 200), 0)
    if bad != 0:
        raise ValueError(f"{where}: a node name is a non-empty string of at most 200, got {bad!r}")
    sign = raw.get("hoist_lowering_positive", True)
    if not isinstance(sign, bool):
        raise ValueError(f"{where}: hoist_lowering_positive must be true or false")
    return NodeMap(
        namespace=raw.get("namespace", NAMESPACE_URI),
        setpoints=dict(raw["setpoints"]),
        accels=dict(accels),
        positions=dict(raw["positions"]),
        speeds=dict(raw["speeds"]),
        angles=dict(angles),
        cable_lengths=raw.get("cable_lengths"),
        watchdog=raw.get("watchdog"),
        body_state=raw.get("body_state"),
        reset=raw.get("reset"),
        hoist_lowering_positive=sign,
    )
