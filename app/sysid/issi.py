"""The ISSI loop over records (Miller 2015, ch. 3; SPEC sec. 5), whoever makes the runs.

Each record is searched for significant modes (`fit_modes`); modes new to the search
(not within NEW_MODE_TOL of a known one) join it, and the next run is shaped with a
low-robustness ZV per known mode, so what is left shows. A peak that fails the
significance test becomes a candidate. Once a run finds nothing new, each candidate
gets an SMA-shaped run that amplifies it and suppresses the known modes, and is tested
there at its own frequency (`confirm_at`), once and at a strict level: confirmed, it
joins the modes and the search goes on; else it is rejected. A lab's records (CSV, shaper
unknown to us) test the open candidates on the next record.

The offline simulation, the live crane and a lab's CSV files feed the same `Issi`:
`next_run()` says what to run, `take(t, Y)` reads its record.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from app.design.modes import design_target
from app.sysid.estimators import fft_peaks
from app.sysid.modal_fit import AMPLITUDE_FLOOR, ModalFit, basis, confirm_at, fit_modes, theta_of
from shapers import ImpulseSequence, TargetMode, design_shaper, to_spec, ummv_shaper

NEW_MODE_TOL = 0.03  # a peak within 3 % of a known mode is that mode again
CONFIRM_WINDOW = 0.03  # a candidate is looked for within +/- 3 % of its frequency
CONFIRM_ALPHA = 0.001  # the confirming test's level (its SMA run amplifies the mode)
CONFIRM_VA = 2.0  # the SMA run amplifies a candidate up to 200 % (if it can)
ESTIMATORS = ("parametric", "fft")
# The most modes the search believes: a crane has four (trolley, swing, twist, roll), and
# each mode doubles the next run's ZV (2^6 = 64 impulses). A noisy record's FFT finds
# peaks that are no modes, run after run; past this many the search stops and says so,
# where it once convolved 2^20 impulses for ten minutes.
MAX_FOUND = 6


@dataclass(frozen=True)
class Run:
    """What to run next: a search run shaped by the modes known, or an SMA run."""

    kind: str  # "search", "confirm" (an SMA run for a candidate) or "record" (a lab's)
    shaper: ImpulseSequence | None  # None: unshaped
    spec: str  # the shaper as a spec string ("none" unshaped)
    candidate_hz: float | None = None


@dataclass
class ModeSearch:
    """The modes known so far, and the shaper that hides them."""

    found: list = field(default_factory=list)  # FittedMode or fft ModeEstimate

    def add(self, peaks: list) -> list:
        """The peaks not within NEW_MODE_TOL of a known mode, or of a larger new peak
        (a long record can split one mode into two close lines); they join `found`."""
        new: list = []
        for p in sorted(peaks, key=lambda e: -e.amplitude):
            if not self.known(p.frequency_hz, new):
                new.append(p)
        new.sort(key=lambda e: e.frequency_hz)
        self.found.extend(new)
        return new

    def known(self, f_hz: float, extra: list = ()) -> bool:
        return any(
            abs(f_hz - m.frequency_hz) <= NEW_MODE_TOL * m.frequency_hz
            for m in [*self.found, *extra]
        )

    def targets(self) -> list[TargetMode]:
        """The modes found, with their damping (a ZV for an undamped mode leaves V =
        pi zeta / 2 at a damped one: 3 % at zeta 0.02)."""
        return [design_target(m, digits=3) for m in sorted(self.found, key=_freq)]

    def shaper(self) -> ImpulseSequence | None:
        """A low-robustness ZV per mode found so far: the next run shows what is left."""
        return design_shaper("zv", _rounded(self.targets())) if self.found else None

    def spec(self) -> str:
        return to_spec("zv", _rounded(self.targets())) if self.found else "none"


def _freq(m) -> float:
    return m.frequency_hz


def _rounded(targets: list[TargetMode]) -> list[TargetMode]:
    # a spec a person reads and types: 5 significant digits is 0.01 % of the frequency
    return [TargetMode(float(f"{m.frequency_hz:.5g}"), m.damping_ratio, m.role) for m in targets]


def confirm_run(known: list[TargetMode], f_hz: float) -> Run:
    """The SMA run for candidate f_hz: amplify it, suppress the known modes. Alone, the
    UM-MV shaper amplifies it 300 %."""
    (target,) = _rounded([TargetMode(f_hz, 0.0, "amplify")])
    if not known:
        spec = to_spec("ummv", [TargetMode(target.frequency_hz)])
        return Run("confirm", ummv_shaper(target.frequency_hz), spec, f_hz)
    modes = [*_rounded(known), target]
    try:
        spec = to_spec("sma", modes, {"va": CONFIRM_VA})
        shaper = design_shaper("sma", modes, {"va": CONFIRM_VA})
    except ValueError:  # 200 % out of reach: the thesis' V_a0 of the initial guess
        spec = to_spec("sma", modes)
        shaper = design_shaper("sma", modes)
    return Run("confirm", shaper, spec, f_hz)


class Issi:
    """The identification's state: modes found, candidates open, runs so far."""

    def __init__(
        self,
        estimator: str = "parametric",
        max_runs: int = 6,
        confirm: tuple[float, ...] | list[float] = (),
    ) -> None:
        if estimator not in ESTIMATORS:
            raise ValueError(f"estimator: must be parametric or fft, got {estimator!r}")
        if confirm and estimator != "parametric":
            raise ValueError("confirm: SMA confirmation tests with the parametric estimator")
        self.estimator, self.max_runs = estimator, max_runs
        self.search = ModeSearch()
        self.iterations: list[dict] = []
        self.first: tuple[np.ndarray, np.ndarray] | None = None  # the first record (t, Y)
        self.open: list[float] = [float(f) for f in confirm]  # candidates to confirm
        self.rejected: list[float] = []
        self._next: Run | None = Run("search", None, "none")
        self._largest = 0.0  # the largest mode amplitude in any record so far
        self.stopped: str | None = None  # why the search stopped before it was done

    @property
    def found(self) -> list:
        return sorted(self.search.found, key=_freq)

    def next_run(self) -> Run | None:
        """The run to make next, None when the identification is complete."""
        return self._next

    def take(self, t: np.ndarray, Y: np.ndarray, run: Run | None = None) -> dict:
        """Read one record (samples x channels); returns its row of the runs table."""
        run = run or Run("record", None, "unknown")  # a lab's record: shaper not known
        Y = np.asarray(Y, float).reshape(len(t), -1)
        self.first = self.first or (np.asarray(t, float), Y)
        fit = self._estimate(t, Y)
        self._largest = max([self._largest, *(m.amplitude for m in fit.modes)])
        new = self.search.add(fit.modes)
        if len(self.search.found) > MAX_FOUND:  # these peaks are no crane's modes
            for m in new:
                self.search.found.remove(m)
            self.stopped = (
                f"stopped after run {len(self.iterations) + 1}: its {self.estimator} peaks "
                f"would make {len(self.search.found) + len(new)} modes (a crane has 4; at "
                f"most {MAX_FOUND} are believed): peaks of noise the estimator cannot tell "
                "from modes, so its new ones are not kept"
            )
            new = []
        confirmed, rejected = [], []
        for f in list(self.open):
            if self.search.known(f):
                self.open.remove(f)  # the search found it by itself (here or before)
                here = [m for m in new if abs(m.frequency_hz - f) <= NEW_MODE_TOL * f]
                if here and run.kind == "confirm" and run.candidate_hz == f:
                    confirmed.append({"candidate_hz": f, "frequency_hz": here[0].frequency_hz,
                                      "p": here[0].p_value})  # fmt: skip
                continue
            # one test per candidate, in its own SMA run (a lab's records: the next one),
            # at a strict level: repeated tests would add up to false confirmations
            if run.kind == "search":
                continue
            if run.kind == "confirm" and run.candidate_hz != f:
                continue
            self.open.remove(f)
            mode, p = confirm_at(t, Y, f, CONFIRM_WINDOW, alpha=CONFIRM_ALPHA, base=fit,
                                 floor=self._floor())  # fmt: skip
            if mode is not None:
                self.search.add([mode])
                confirmed.append({"candidate_hz": f, "frequency_hz": mode.frequency_hz, "p": p})
            else:
                self.rejected.append(f)
                rejected.append({"candidate_hz": f, "p": p})
        c = fit.candidate
        opened = None
        if c is not None and not self._seen(c.frequency_hz):
            self.open.append(c.frequency_hz)
            opened = {"frequency_hz": c.frequency_hz, "p": c.p_value}
        row = {
            "iteration": len(self.iterations) + 1,
            "kind": run.kind,
            "spec": run.spec,
            "shaper": None if run.shaper is None else run.shaper.to_dict(),
            "candidate_hz": run.candidate_hz,
            "peaks_hz": [m.frequency_hz for m in fit.modes],
            "p_values": [getattr(m, "p_value", None) for m in fit.modes],
            "new_hz": sorted(
                {m.frequency_hz for m in new} | {x["frequency_hz"] for x in confirmed}
            ),
            "confirmed": confirmed,
            "rejected": rejected,
            "opened": opened,
            "noise_sd": fit.noise_sd,
        }
        self.iterations.append(row)
        self._next = None if self.stopped else self._plan(bool(new or confirmed))
        return row

    def _seen(self, f_hz: float) -> bool:
        return self.search.known(f_hz) or any(
            abs(f_hz - g) <= NEW_MODE_TOL * g for g in [*self.open, *self.rejected]
        )

    def _estimate(self, t: np.ndarray, Y: np.ndarray) -> ModalFit:
        if self.estimator == "fft":  # the thesis' peak picker, on the first channel
            return ModalFit(fft_peaks(np.asarray(t), Y[:, 0]))
        return fit_modes(t, Y, floor=self._floor())

    def _floor(self) -> float:
        # model error grows with the largest swing, so does the smallest mode believed
        return AMPLITUDE_FLOOR * self._largest

    def _plan(self, progressed: bool) -> Run | None:
        if len(self.iterations) >= self.max_runs:
            return None
        if progressed:
            return Run("search", self.search.shaper(), self.search.spec())
        if self.open:
            return confirm_run(self.search.targets(), self.open[0])
        return None

    def confirm_spec(self) -> str | None:
        """The spec of the SMA run that would confirm the first open candidate."""
        return confirm_run(self.search.targets(), self.open[0]).spec if self.open else None

    def to_dict(self) -> dict:
        return {
            "next_shaper": self.search.spec(),  # the run that hides every mode found
            "candidates_hz": list(self.open),
            "rejected_hz": list(self.rejected),
            "confirm_shaper": self.confirm_spec(),
            "stopped": self.stopped,
        }


def run_procedure(record: Callable[[Run, int], tuple[np.ndarray, np.ndarray]], issi: Issi) -> Issi:
    """Make every run the identification asks for: record(run, k) -> (t, Y) for the k-th
    run (from 0). Offline and in tests; the live crane runs its own loop (it moves)."""
    while (run := issi.next_run()) is not None:
        t, Y = record(run, len(issi.iterations))
        issi.take(t, Y, run)
    return issi


def fit_channels(t: np.ndarray, Y: np.ndarray, found: list) -> list[dict]:
    """Every channel fitted at the identified modes together (linear least squares):
    amplitude per channel and the mode shape (each channel : channel 0, signed).
    Dropouts on any channel are left out."""
    Y = np.asarray(Y, float).reshape(len(t), -1)
    m = np.all(Y != 0.0, axis=1)
    found = sorted(found, key=_freq)
    theta = theta_of([(f.frequency_hz, getattr(f, "damping_ratio", None)) for f in found])
    A = basis(np.asarray(t)[m] - t[0], theta)
    coef, *_ = np.linalg.lstsq(A, Y[m], rcond=None)
    out = []
    for k, f in enumerate(found):
        z = coef[1 + 2 * k] - 1j * coef[2 + 2 * k]  # one phasor per channel
        ref = z[0]
        out.append(
            {
                "frequency_hz": f.frequency_hz,
                "frequency_sd_hz": getattr(f, "frequency_sd_hz", None),
                "damping_ratio": getattr(f, "damping_ratio", None),
                "damping_sd": getattr(f, "damping_sd", None),
                "p_value": getattr(f, "p_value", None),
                "amplitude_deg": [float(abs(x)) for x in z],
                "shape": [float(np.real(x / ref)) for x in z] if abs(ref) > 0 else
                [0.0] * len(z),
            }
        )  # fmt: skip
    return out
