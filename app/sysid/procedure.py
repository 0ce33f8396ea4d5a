"""Input-Shaped System Identification, frequency part (Miller 2015, ch. 3):
the crane's own drives make the excitation, no shaker.

1. apply the 1/2 BCB (accelerate for t_a, then coast) on one axis, measure the hook
   angles with the camera; 2. find the spectral peaks; 3. design a low-robustness ZV
   for every mode found so far; 4. repeat the move shaped, which hides the known modes
   and lets smaller ones show; 5. stop when a run finds nothing new.
Hook 1 and hook 2 are then fitted at the identified frequencies together, giving each
mode's response amplitude on each hook and the mode shape (hook 2 : hook 1).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from app.sysid.camera import Camera, dropout_mask
from app.sysid.issi import Issi, Run, fit_channels, run_procedure
from app.sysid.modal_fit import basis, natural_hz, refine, theta_of
from plant import CraneConfig, run_segments
from plant.moves import BRIDGE, TROLLEY, AxisCommand, segments, shape_steps
from shapers import ImpulseSequence, half_bcb_shaper, trapezoid_shaper


@dataclass
class Identification:
    axis: str
    modes: list[dict] = field(default_factory=list)
    iterations: list[dict] = field(default_factory=list)
    move_m: float | None = None  # the reference: None = the 1/2 BCB, else a full move
    issi: dict = field(default_factory=dict)  # next_shaper, open and rejected candidates

    def to_dict(self) -> dict:
        return {
            "axis": self.axis,
            "reference": "half_bcb" if self.move_m is None else f"move {self.move_m:g} m",
            "modes": self.modes,
            "iterations": self.iterations,
            **self.issi,
        }


def reference(c: CraneConfig, move_m: float | None = None) -> ImpulseSequence:
    """The reference command as acceleration impulses (units of max_accel): the 1/2 BCB
    (accelerate for t_a, then coast), or a full BCB move of move_m metres."""
    lim = c.limits
    if move_m is None:
        return half_bcb_shaper(lim.max_velocity / lim.max_accel)
    if not 0.05 <= move_m <= 20:
        raise ValueError(f"move_m: must be within 0.05-20 m, got {move_m}")
    return trapezoid_shaper(move_m, lim.max_accel, lim.max_velocity)


def reference_record(
    c: CraneConfig,
    axis: str,
    shaper: ImpulseSequence | None,
    record_s: float,
    camera: Camera,
    move_m: float | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(t, hook-1 angle, hook-2 angle) in degrees after the shaped reference command:
    while coasting after a 1/2 BCB, or at rest after a full move of move_m."""
    ref = reference(c, move_m)
    steps = (ref.times, c.limits.max_accel * ref.amplitudes)
    sh = None if shaper is None else (shaper.times, shaper.amplitudes)
    t_steps, jumps = shape_steps(*steps, sh)
    cmd = AxisCommand(BRIDGE if axis == "bridge" else TROLLEY, t_steps, jumps)
    t_end = cmd.end
    seg_t, seg_acc = segments([cmd], t_end + record_s)
    tr = run_segments(c, seg_t, seg_acc, record_every=2)
    if tr.status != "ok":
        raise ValueError(f"the identification move failed: {tr.status}")
    ang = tr.angles(c.suspension_height)
    key = "phi" if axis == "bridge" else "theta"
    sel = tr.t >= t_end
    out = []
    for i, hook in enumerate((1, 2)):
        cam = dataclasses.replace(camera, seed=camera.seed + 7919 * i)  # independent per hook
        ts, y = cam.measure(tr.t[sel], np.degrees(ang[f"{key}_{hook}"][sel]))
        out.append((ts, y))
    return out[0][0], out[0][1], out[1][1]


def identify_frequencies(
    c: CraneConfig,
    axis: str = "bridge",
    camera: Camera | None = None,
    estimator: str = "parametric",
    record_s: float = 60.0,
    max_iterations: int = 6,
    move_m: float | None = None,
    confirm: tuple[float, ...] = (),
) -> Identification:
    """Frequencies (and shapes) by repeated shaped runs, SMA runs for the candidates
    (and for the frequencies in `confirm`); move_m None = the 1/2 BCB."""
    if axis not in ("bridge", "trolley"):
        raise ValueError(f"--axis must be bridge or trolley, got {axis!r}")
    camera = camera or Camera()
    ident = Identification(axis, move_m=move_m)

    def record(run: Run, k: int) -> tuple[np.ndarray, np.ndarray]:
        cam = dataclasses.replace(camera, seed=camera.seed + 1000 * k)  # its own noise
        t, y1, y2 = reference_record(c, axis, run.shaper, record_s, cam, move_m)
        return t, np.column_stack([y1, y2])

    issi = run_procedure(record, Issi(estimator, max_iterations, confirm))
    ident.iterations = issi.iterations
    ident.issi = issi.to_dict()
    # the first (unshaped) record carries every mode: fit both hooks there
    ident.modes = fit_channels(*issi.first, issi.found) if issi.found else []
    return ident


def amplifier(found: list[dict], k: int) -> ImpulseSequence:
    """SMA shaper suppressing every identified mode but k, amplifying k."""
    from shapers import TargetMode, residual_vibration, sma_design
    from shapers.sma import sma_initial_guess

    fk = found[k]["frequency_hz"]
    others = [TargetMode(o["frequency_hz"]) for j, o in enumerate(found) if j != k]
    if not others:
        return ImpulseSequence.impulse()
    # bound V_a >= V_a0 of the thesis' initial guess, capped at 100 %: the mode must
    # show, not be amplified for a record (a high-frequency V_a0 can be ~10)
    va0 = float(residual_vibration(sma_initial_guess(others, TargetMode(fk)), fk))
    return sma_design(others, TargetMode(fk, 0.0, "amplify", min(va0, 1.0))).shaper


def amplified_response(
    t: np.ndarray, y1: np.ndarray, y2: np.ndarray, mode: dict
) -> tuple[list[float], float]:
    """([hook 1, hook 2] amplitude at the record's start, the record's own frequency).

    The amplified mode swings larger than in the first run, and a large swing runs
    slower (a wide payload's roll: 0.8 % at 4 m, 70 kg), so a fit held at f_k loses
    amplitude to phase drift: the frequency is refitted on the stronger hook.
    """
    msk = dropout_mask(y1) & dropout_mask(y2)
    fk, z = mode["frequency_hz"], mode["damping_ratio"] or 0.0
    theta = theta_of([(fk, z)])
    tv = t[msk] - t[0]
    strong = max((y1, y2), key=lambda y: float(np.var(y[msk])))
    theta = refine(tv, strong[msk], theta)
    A = basis(tv, theta)
    amps = []
    for y in (y1, y2):
        coef, *_ = np.linalg.lstsq(A, y[msk], rcond=None)
        amps.append(float(np.hypot(coef[1], coef[2])))
    return amps, float(natural_hz(theta)[0])


def amplitude_result(
    mode: dict, sma: ImpulseSequence, total: ImpulseSequence, amps: list[float], f_run: float
) -> dict:
    """Per unit impulse = residual / V(total, f_k), the total shaper factor (the
    reference x SMA, in units of one max_accel step)."""
    from shapers import residual_vibration

    factor = float(residual_vibration(total, mode["frequency_hz"]))
    return {
        "frequency_hz": mode["frequency_hz"],
        "sma_run_hz": f_run,
        "sma_impulses": sma.n,
        "total_shaper_factor": factor,
        "residual_deg": amps,
        "per_impulse_deg": [a / factor for a in amps],
    }


def identify_amplitudes(
    c: CraneConfig,
    ident: Identification,
    camera: Camera | None = None,
    record_s: float = 60.0,
) -> list[dict]:
    """Per-impulse amplitude of each identified mode on each hook (thesis ch. 3).

    For mode k an SMA shaper suppresses every other identified mode and amplifies k;
    the reference command is the identification's own (the 1/2 BCB, as the crane's
    mode periods exceed t_a, or a full move), and the total shaper is the reference
    convolved with the SMA. The residual amplitude on each hook divided by the total
    shaper factor V(total, f_k) is the amplitude of mode k per unit impulse. The
    acceleration stays the same in every run.
    """
    camera = camera or Camera()
    ref = reference(c, ident.move_m)
    out = []
    for k, m in enumerate(ident.modes):
        sma = amplifier(ident.modes, k)
        t, y1, y2 = reference_record(c, ident.axis, sma, record_s, camera, ident.move_m)
        total = ref.convolve(sma)
        out.append(amplitude_result(m, sma, total, *amplified_response(t, y1, y2, m)))
    return out
