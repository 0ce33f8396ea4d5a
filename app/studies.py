"""Study protocols as data: the thesis' MBO, CBO and PMBT designs, or a JSON file.

A protocol gives each participant a trial list (distance, shaped or not, payload
mass) in a reproducible order (seeded), the pendant mode, and the shapers to use.
Shaper frequencies come from the modal analysis of the study crane (the thesis used
the frequencies measured on its real crane: trolley 0.43 Hz, bridge 0.39 Hz, ...).
The damping model is on: like the real crane, residual sway decays.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from plant import CraneConfig, axis_modes, study

from .trials import TrialSpec


@dataclass
class Protocol:
    name: str
    pendant_mode: str  # "step" (fixed-step) or "hold" (hold-to-run)
    trials: list[dict]  # per participant, before ordering: {"distance", "shaped", "payload_mass"}
    order: str = "as_listed"  # or "random" (seeded per participant)
    bridge_shaper: str = ""  # spec; "" = from the modal analysis ("zv2")
    trolley_shaper: str = ""
    practice: int = 1  # practice trials before the recorded ones
    counterbalance: bool = True  # as_listed: every other participant runs shaped first
    description: str = ""
    extra: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        return asdict(self)

    def trial_list(self, participant_index: int, seed: int) -> list[TrialSpec]:
        rows = [dict(r) for r in self.trials]
        rng = np.random.default_rng([seed, participant_index])
        if self.order == "random":
            rows = [rows[i] for i in rng.permutation(len(rows))]
        elif self.counterbalance and participant_index % 2 == 1:
            # swap each (unshaped, shaped) pair: half the participants meet shaping first
            for k in range(0, len(rows) - 1, 2):
                if rows[k]["distance"] == rows[k + 1]["distance"]:
                    rows[k], rows[k + 1] = rows[k + 1], rows[k]
        specs = [
            TrialSpec(r["distance"], bool(r["shaped"]), r.get("payload_mass", 7.0)) for r in rows
        ]
        practice = [
            TrialSpec(specs[0].distance, s, specs[0].payload_mass, practice=True)
            for s in (False, True)[: self.practice]
        ]
        return practice + specs


def study_config(payload_mass: float = 7.0) -> CraneConfig:
    return study().replace(damping=True, payload_mass=payload_mass)


def default_shapers(name: str, c: CraneConfig) -> tuple[str, str]:
    """(trolley spec, bridge spec) for a thesis protocol on configuration c."""
    (trolley,) = axis_modes(c, "trolley")
    br = axis_modes(c, "bridge")
    t_spec = f"zv:{trolley.frequency_hz:.4f}:{trolley.damping_ratio:.4f}"
    swing, twist = br[0], br[1]
    if name == "mbo":  # two-mode ZV
        b_spec = "*".join(f"zv:{m.frequency_hz:.4f}:{m.damping_ratio:.4f}" for m in (swing, twist))
    elif name == "cbo":  # two-mode SI, zeta 0.065 and 0.03 as in the thesis, 5 %
        b_spec = (
            f"si:{0.95 * swing.frequency_hz:.4f}-{1.05 * swing.frequency_hz:.4f}@0.065,"
            f"{0.95 * twist.frequency_hz:.4f}-{1.05 * twist.frequency_hz:.4f}@0.03:0.05"
        )
    else:  # three-mode SI
        b_spec = (
            "si:"
            + ",".join(
                f"{0.95 * m.frequency_hz:.4f}-{1.05 * m.frequency_hz:.4f}@{m.damping_ratio:.4f}"
                for m in br
            )
            + ":0.05"
        )
    return t_spec, b_spec


def mbo() -> Protocol:
    trials = [{"distance": d, "shaped": s} for d in (1.1, 1.2, 1.3, 1.4) for s in (False, True)]
    return Protocol(
        "mbo",
        "step",
        trials,
        "as_listed",
        description=(
            "fixed-step pendant, L_x 1.1-1.4 m, unshaped then shaped per distance (thesis MBO)"
        ),
    )


def cbo(seed: int = 0) -> Protocol:
    rng = np.random.default_rng(seed)
    ds = sorted(rng.choice(np.round(np.arange(1.0, 2.01, 0.1), 1), 4, replace=False).tolist())
    trials = [{"distance": d, "shaped": s} for d in ds for s in (False, True)]
    return Protocol(
        "cbo",
        "hold",
        trials,
        "random",
        description=(
            "hold-to-run pendant, 4 random L_x in 1.0-2.0 m x both settings, random order"
            " (thesis CBO)"
        ),
    )


def pmbt() -> Protocol:
    trials = [
        {"distance": d, "shaped": s, "payload_mass": m}
        for m in (7.0, 35.0, 70.0)
        for d in (1.1, 1.25, 1.4)
        for s in (False, True)
    ]
    return Protocol(
        "pmbt",
        "hold",
        trials,
        "random",
        description=(
            "three payload masses x three distances x both settings, three-mode SI (thesis PMBT)"
        ),
    )


def load_protocol(name_or_path: str, seed: int = 0) -> Protocol:
    builtin = {"mbo": lambda: mbo(), "cbo": lambda: cbo(seed), "pmbt": lambda: pmbt()}
    if name_or_path in builtin:
        return builtin[name_or_path]()
    path = Path(name_or_path)
    if not path.exists():
        raise ValueError(f"--protocol: {name_or_path!r} is neither mbo, cbo, pmbt nor a file")
    try:
        data = json.loads(path.read_text())
        p = Protocol(**data)
    except (json.JSONDecodeError, TypeError) as exc:
        raise ValueError(f"--protocol: {path} is not a valid protocol: {exc}") from None
    if p.pendant_mode not in ("step", "hold"):
        raise ValueError("--protocol: pendant_mode must be step or hold")
    for t in p.trials:
        if not {"distance", "shaped"} <= set(t) or not 0 < float(t["distance"]) <= 6:
            raise ValueError("--protocol: each trial needs distance (0-6 m) and shaped")
    return p
