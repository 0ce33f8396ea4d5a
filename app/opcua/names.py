"""The OPC UA names both of our servers use: the live crane (`serve --opcua`) and the
virtual PLC (`virtual-plc`), so a client written for one reads the other the same way.

The structure follows OPC 40020-1 (Cranes and Hoists, 1.00, 2023) where it applies: a
crane system holds motion devices (bridge, trolleys, hoists), each of a
CraneMotionDeviceCategoryEnum category, each with one axis whose ParameterSet carries
ActualPosition and ActualSpeed (OPC 40010-1 AxisType) and whose Operational group carries
the CraneAxisFunction. The browse names are theirs; the NodeIds are strings of our own
("Bridge.ActualPosition"), so a mapping file names a node in one readable word.
"""

from __future__ import annotations

NAMESPACE_URI = "urn:dualhoist:crane"

# OPC 40020-1 Table 29, CraneMotionDeviceCategoryEnum
CATEGORY = {"HOIST": 0, "TROLLEY_TRAVERSE": 1, "BRIDGE_OR_GANTRY_TRAVEL": 2}
# OPC 40020-1 Table 18, CraneAxisFunction (the values we use of 0-8)
AXIS_FUNCTION = {"RATED_SPEED": 0, "INCHING": 3, "ANTISWAY": 4}
# OPC 40020-1 Table 25, CraneOperationalModeEnum
OPERATIONAL_MODE_MANUAL = 1

# device browse name -> (our drive channel, its category)
DEVICES = {
    "Bridge": ("bridge", "BRIDGE_OR_GANTRY_TRAVEL"),
    "Trolley1": ("trolley_1", "TROLLEY_TRAVERSE"),
    "Trolley2": ("trolley_2", "TROLLEY_TRAVERSE"),
    "Hoist1": ("hoist_1", "HOIST"),
    "Hoist2": ("hoist_2", "HOIST"),
}
CHANNEL_DEVICE = {ch: dev for dev, (ch, _) in DEVICES.items()}

# the pendant's axes as a client names them -> (pendant axis, unit)
PENDANT_AXES = {
    "bridge": ("bridge", "both"),
    "trolley": ("trolley", "both"),
    "trolley1": ("trolley", 1),
    "trolley2": ("trolley", 2),
    "hoist": ("hoist", "both"),
    "hoist1": ("hoist", 1),
    "hoist2": ("hoist", 2),
}

# the payload's angles (rad), as the snapshot names them
ANGLES = ("phi_1", "phi_2", "theta_1", "theta_2", "beta", "gamma", "psi")


def angle_node(name: str) -> str:
    """'phi_1' -> 'Load.Phi1' (the angle's NodeId string)."""
    head, _, tail = name.partition("_")
    return f"Load.{head.capitalize()}{tail}"


def pendant_axis(name: str) -> tuple[str, int | str]:
    """A client's axis name (bridge, trolley, trolley1, ..., hoist2) -> pendant axis and
    unit; ValueError lists the names."""
    key = str(name).strip().lower().replace("_", "")
    if key not in PENDANT_AXES:
        raise ValueError(f"Axis must be one of {', '.join(PENDANT_AXES)}, got {name!r}")
    return PENDANT_AXES[key]
