"""The baseline the thesis argues against (Miller 2015, ch. 2, Figs. 2.1-2.2): a plain
transfer-function fit, as MATLAB's `tfest` makes one, misidentified the 0.79 Hz mode as
1.44 or 1.24 Hz at 4 deg noise with 15 camera dropouts.

Ours is an output-error fit of a rational transfer function of fixed order from the
bridge's velocity to a hook angle, on the same kind of record ISSI reads: an ARX least
squares fit gives the start, then scipy's Levenberg-Marquardt minimizes the simulated
output's error (lfilter of the model on the input) over the numerator and denominator.
Discrete time, where tfest is continuous: at the camera's 30 Hz the 0.4 Hz poles sit
within 0.08 of z = 1, where a sixth-degree polynomial's roots are ill-conditioned, so
the record is averaged down to 5 Hz first. The modes are the denominator's complex
poles. It has no significance test and no idea of dropouts: it fits what it is given,
which is the point of the comparison.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from app.sysid.camera import Camera
from plant import CraneConfig, run_segments
from plant.moves import BRIDGE, AxisCommand, segments, shape_steps

RATE_HZ = 5.0  # the fit's sampling rate, after averaging the camera's samples
F_BAND_HZ = (0.1, 3.0)  # the modes reported: the complex poles in this band


def input_output_record(
    c: CraneConfig, camera: Camera, record_s: float = 60.0
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(t, bridge velocity m/s, hook-2 angle deg as the camera reports it) from the start
    of the 1/2 BCB reference move: a transfer-function fit needs the input too."""
    from app.sysid.procedure import reference

    ref = reference(c)
    t_steps, jumps = shape_steps(ref.times, c.limits.max_accel * ref.amplitudes, None)
    cmd = AxisCommand(BRIDGE, t_steps, jumps)
    seg_t, seg_acc = segments([cmd], cmd.end + record_s)
    tr = run_segments(c, seg_t, seg_acc, record_every=2)
    if tr.status != "ok":
        raise ValueError(f"the reference move failed: {tr.status}")
    ang = tr.angles(c.suspension_height)
    cam = dataclasses.replace(camera, seed=camera.seed + 7919)  # hook 2's camera, as ISSI's
    ts, y = cam.measure(tr.t, np.degrees(ang["phi_2"]))
    return ts, np.interp(ts, tr.t, tr.drive_vel[:, 0]), y


def tf_fit_modes(t: np.ndarray, u: np.ndarray, y: np.ndarray, n_modes: int = 3) -> list[dict]:
    """The modes of an output-error fit with 2 n_modes poles (and as many zeros) from u
    to y: [{frequency_hz, damping_ratio}] in frequency order, those in F_BAND_HZ."""
    from scipy.optimize import least_squares
    from scipy.signal import lfilter

    q = max(1, int(round(1.0 / (RATE_HZ * float(np.median(np.diff(t)))))))
    n = len(y) // q * q
    t, u, y = (np.asarray(a, float)[:n].reshape(-1, q).mean(axis=1) for a in (t, u, y))
    dt = float(np.median(np.diff(t)))
    na = nb = 2 * n_modes
    k0 = max(na, nb)
    if len(y) <= 4 * (na + nb):
        raise ValueError(f"a transfer-function fit of {na} poles needs a longer record")
    # ARX: y[k] + f_1 y[k-1] + ... + f_na y[k-na] = b_1 u[k-1] + ... + b_nb u[k-nb]
    regress = np.array([np.concatenate([-y[k - na : k][::-1], u[k - nb : k][::-1]])
                        for k in range(k0, len(y))])  # fmt: skip
    start, *_ = np.linalg.lstsq(regress, y[k0:], rcond=None)

    def error(p: np.ndarray) -> np.ndarray:
        return lfilter(np.concatenate([[0.0], p[na:]]), np.concatenate([[1.0], p[:na]]), u) - y

    fit = least_squares(error, start, method="lm", max_nfev=200 * (na + nb))
    poles = np.roots(np.concatenate([[1.0], fit.x[:na]])).astype(complex)
    s = np.log(poles[poles.imag > 1e-9]) / dt
    out = [{"frequency_hz": float(abs(x) / (2 * np.pi)), "damping_ratio": float(-x.real / abs(x))}
           for x in s]  # fmt: skip
    lo, hi = F_BAND_HZ
    return sorted((m for m in out if lo <= m["frequency_hz"] <= hi),
                  key=lambda m: m["frequency_hz"])  # fmt: skip


def tf_baseline(c: CraneConfig, camera: Camera, record_s: float = 60.0) -> list[dict]:
    """tf_fit_modes on the reference move's record, at the camera's noise and dropouts."""
    t, u, y = input_output_record(c, camera, record_s)
    return tf_fit_modes(t, u, y)
