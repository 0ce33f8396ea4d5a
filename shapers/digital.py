"""Shapers digitized to a controller's fixed cycle T: every impulse on a sample.

A PLC or a drive runs its shaper every T (4-20 ms); an impulse between two samples must
move onto them. Two ways:
- `split` (after Murphy and Watanabe, "Digital shaping filters for reducing machine
  vibration", IEEE Trans. Robotics and Automation 8(2), 1992): the impulse (t, A) with
  kT <= t < (k+1)T becomes two, at kT and (k+1)T, weighted so that their residual
  vibration vector at the design mode, sum a_j e^{(zeta w + i w_d) t_j}, is the
  impulse's own. Solved exactly (two real unknowns, one complex equation; the
  determinant is e^{zeta w (2k+1) T} sin(w_d T), so T must stay below a quarter of the
  mode's period). The whole sequence is then scaled to the original gain, which keeps a
  zero at the design mode a zero. A convolved spec ('zv:0.39*zv:0.48') is split factor
  by factor, each at its own mode, so every factor's mode keeps its zero.
- `round`: each impulse to the nearest sample (the plain way, for comparison): its
  residual grows about as w dt, dt the time moved.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .registry import parse_design, parse_spec, to_spec
from .sequence import ImpulseSequence
from .vibration import residual_vibration

METHODS = ("split", "round")
MIN_CYCLE_S, MAX_CYCLE_S = 1e-4, 0.1  # 0.1 ms to 100 ms: any drive or PLC task


@dataclass(frozen=True)
class DigitalShaper:
    """Weights on samples 0..n of a cycle; `design` is the spec it came from."""

    cycle_s: float
    taps: np.ndarray  # weight of sample k (delay k T), k = 0..len-1
    method: str
    design: str
    modes: tuple[tuple[float, float], ...]  # (Hz, zeta) the design was made for

    @property
    def sequence(self) -> ImpulseSequence:
        """The taps as impulses on the samples (zero taps left out)."""
        k = np.flatnonzero(self.taps)
        return ImpulseSequence(k * self.cycle_s, self.taps[k])

    def residuals(self) -> list[float]:
        """Residual vibration at each design mode (1.0 = an unshaped impulse's)."""
        return [float(residual_vibration(self.sequence, f, z)) for f, z in self.modes]

    def filter(self, u: np.ndarray) -> np.ndarray:
        """y[n] = sum_k taps[k] u[n - k] (u before sample 0 is 0): what an export runs."""
        return np.convolve(np.asarray(u, float), self.taps)[: len(u)]


def _check_cycle(cycle_s: float) -> float:
    if not (isinstance(cycle_s, int | float) and math.isfinite(cycle_s)):
        raise ValueError("cycle: a number of seconds")
    if not MIN_CYCLE_S <= cycle_s <= MAX_CYCLE_S:
        raise ValueError(f"cycle: {1e3 * cycle_s:g} ms is outside 0.1-100 ms")
    return float(cycle_s)


def _phasor(t: np.ndarray, f: float, zeta: float) -> np.ndarray:
    w = 2 * math.pi * f
    return np.exp((zeta * w + 1j * w * math.sqrt(1 - zeta * zeta)) * t)


def split_taps(seq: ImpulseSequence, cycle_s: float, f: float, zeta: float) -> np.ndarray:
    """Murphy and Watanabe's split of every impulse onto its two neighbouring samples,
    exact at (f, zeta), then scaled back to the sequence's gain."""
    if f * cycle_s >= 0.25:
        quarter = 250 / f  # ms
        raise ValueError(
            f"cycle: {1e3 * cycle_s:g} ms is too long for a {f:g} Hz mode"
            f" (the split needs less than a quarter period, {quarter:g} ms)"
        )
    n = int(math.ceil(seq.times[-1] / cycle_s - 1e-9)) + 2
    taps = np.zeros(n)
    for t, a in zip(seq.times, seq.amplitudes):
        k = math.floor(t / cycle_s + 1e-9)
        frac = t / cycle_s - k
        if abs(frac) < 1e-9:  # already on a sample
            taps[k] += a
            continue
        p0, p1 = _phasor(np.array([k, k + 1]) * cycle_s, f, zeta)
        target = a * _phasor(np.array([t]), f, zeta)[0]
        m = np.array([[p0.real, p1.real], [p0.imag, p1.imag]])
        a0, a1 = np.linalg.solve(m, [target.real, target.imag])
        taps[k] += a0
        taps[k + 1] += a1
    return taps * (seq.amplitudes.sum() / taps.sum())


def round_taps(seq: ImpulseSequence, cycle_s: float) -> np.ndarray:
    n = int(round(seq.times[-1] / cycle_s)) + 1
    taps = np.zeros(n)
    np.add.at(taps, np.rint(seq.times / cycle_s).astype(int), seq.amplitudes)
    return taps


def _trim(taps: np.ndarray) -> np.ndarray:
    nz = np.flatnonzero(np.abs(taps) > 0)
    return taps[: nz[-1] + 1] if nz.size else taps[:1]


def _factors(spec: str) -> list[str]:
    """The spec's factors, a per-mode type's modes each a factor of its own ('zv:a,b' is
    zv:a * zv:b): each is then split at its own mode, where the split is exact."""
    out = []
    for factor in spec.split("*"):
        try:
            st, targets, params = parse_design(factor)
        except ValueError:
            out.append(factor)
            continue
        if st.per_mode and len(targets) > 1:
            out += [to_spec(st.name, [m], params) for m in targets]
        else:
            out.append(factor)
    return out


def digitize(spec: str, cycle_s: float, method: str = "split") -> DigitalShaper:
    """The shaper of a spec on a cycle of cycle_s, by `split` or `round`."""
    cycle_s = _check_cycle(cycle_s)
    if method not in METHODS:
        raise ValueError(f"method: one of {', '.join(METHODS)}, got {method!r}")
    taps = np.ones(1)
    modes: list[tuple[float, float]] = []
    for factor in _factors(spec):
        seq = parse_spec(factor)
        try:
            _, targets, _ = parse_design(factor)
        except ValueError:
            targets = []
        found = [(m.frequency_hz, m.damping_ratio) for m in targets if m.frequency_hz]
        modes += found
        if method == "round" or seq.n == 1 or not found:  # (nothing to split at: rounding)
            part = round_taps(seq, cycle_s)
        else:
            part = split_taps(seq, cycle_s, *min(found))  # the factor's lowest mode
        taps = np.convolve(taps, part)
    return DigitalShaper(cycle_s, _trim(taps), method, spec.strip(), tuple(modes))
