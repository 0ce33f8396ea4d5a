"""The shaper table: one row per type, the one place that knows the types.

Every row gives a label, a parameter schema, its spec grammar and a uniform
`design(modes, params) -> ImpulseSequence`. The CLI, REST, the design panel,
studies and the live runtime iterate this table; none of them dispatch on a name.
Spec strings are for the edges only (display, storage, CLI, REST):

  TYPE:MODES[:KEY=VALUE...]     MODES = MODE[,MODE...]   MODE = HZ[@ZETA]
  zv:0.41                       ZV at 0.41 Hz
  zv:0.41@0.05                  with damping ratio 0.05
  zv:0.3842,0.4538,0.7959       one ZV per mode, convolved
  ei:0.4:vtol=0.05              EI, V_tol 5 %
  si:0.3842@0.065,0.7959@0.03:vtol=0.05:insensitivity=0.1
  si:0.34-0.42@0.065            SI over an explicit band LO-HI[@ZETA]
  sma:+0.4538,0.3842,0.7959:va=0.65   SMA: '+' marks the amplified mode
  zv:0.38*zv:0.79               '*' convolves factors
  trapezoid:distance=1.2:accel=1:v_max=0.33   a BCB move (no modes)

`to_spec(type, modes, params)` writes the canonical form; parsing it gives the
same type, modes and parameters back.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from importlib import import_module
from typing import TYPE_CHECKING

from .bounds import SMA_MAX_IMPULSES

if TYPE_CHECKING:  # the table is read without numpy (`dualhoist --help`); designs import it
    from .sequence import ImpulseSequence
    from .target import TargetMode


def _numeric(module: str, name: str):
    """shapers.<module>.<name>, imported when a design or a parse first needs it."""
    return getattr(import_module(f"{__package__}.{module}"), name)


@dataclass(frozen=True)
class Param:
    """One design parameter: name, default (None: not set), bounds, units for display."""

    name: str
    default: float | None
    low: float
    high: float
    about: str
    percent: bool = False  # a fraction shown in % in the UI
    low_open: bool = True  # low is excluded (a value must exceed it)

    def check(self, value: float | None) -> float | None:
        if value is None:
            if self.default is None:
                return None
            value = self.default
        try:
            value = float(value)
        except (TypeError, ValueError):
            raise ValueError(f"{self.name}: must be a number, got {value!r}") from None
        below = value <= self.low if self.low_open else value < self.low
        if not math.isfinite(value) or below or value > self.high:
            low = f"{'(' if self.low_open else '['}{self.low:g}"
            raise ValueError(f"{self.name}: must be in {low}, {self.high:g}], got {value!r}")
        return value


VTOL = Param("vtol", 0.05, 0.001, 0.5, "tolerable vibration V_tol", percent=True, low_open=False)
INSENSITIVITY = Param(
    "insensitivity", 0.1, 0.0, 0.9, "SI: keep V <= V_tol within +/- this of each mode", True
)
VA = Param(
    "va", None, 0.0, float(SMA_MAX_IMPULSES), "SMA: V_a bound (default V_a0 of the initial guess)",
    True,
)  # fmt: skip
VJ = Param("vj", 0.0, 0.0, 0.99, "SMA: V bound on the suppressed modes", True, low_open=False)
KA = Param("ka", 1.0, 0.0, 5.0, "SMA: raise V_a by this factor")


@dataclass(frozen=True)
class ShaperType:
    name: str
    label: str
    about: str
    params: tuple[Param, ...]
    build: Callable[[Sequence[TargetMode], Mapping[str, float | None]], ImpulseSequence]
    roles: bool = False  # modes carry suppress/amplify roles (SMA)
    bands: bool = False  # modes may carry explicit bands (SI)
    # designed mode by mode (a product of one-mode factors): a live shaper of this type
    # can follow each mode's phase while the cables change length
    per_mode: bool = False
    recommend: bool = False  # a candidate of the recommender (robust single-purpose types)
    # designed by a numerical search (LPs, SLSQP): a tenth of a second to seconds, where
    # the closed forms take a millisecond; servers run these in a design child
    searched: bool = False

    def checked_params(self, params: Mapping[str, object] | None) -> dict[str, float | None]:
        """The row's parameters with defaults filled in; ValueError names a bad one."""
        params = dict(params or {})
        names = {p.name for p in self.params}
        extra = sorted(set(params) - names)
        if extra:
            takes = ", ".join(sorted(names)) or "no parameters"
            raise ValueError(f"{extra[0]}: {self.name} takes {takes}")
        return {p.name: p.check(params.get(p.name)) for p in self.params}

    def design(
        self, modes: Sequence[TargetMode], params: Mapping[str, object] | None = None
    ) -> ImpulseSequence:
        """The shaper for these modes and parameters (ValueError with the reason)."""
        if not modes:
            raise ValueError("modes: give at least one mode")
        if not self.roles and any(m.role == "amplify" for m in modes):
            raise ValueError(f"modes: only SMA amplifies a mode, not {self.label}")
        if not self.bands and any(m.band_hz for m in modes):
            raise ValueError(f"modes: only SI takes frequency bands, not {self.label}")
        return self.build(list(modes), self.checked_params(params))

    @property
    def grammar(self) -> str:
        mode = "[+]HZ[@ZETA]" if self.roles else ("HZ|LO-HI[@ZETA]" if self.bands else "HZ[@ZETA]")
        keys = "".join(f"[:{p.name}=V]" for p in self.params)
        return f"{self.name}:{mode}[,...]{keys}"


def _each(single: str):
    """A one-mode closed form (by name) convolved over every mode (one factor per mode)."""

    def build(modes: Sequence[TargetMode], _: Mapping) -> ImpulseSequence:
        one, convolve_all = _numeric("closed_form", single), _numeric("closed_form", "convolve_all")
        return convolve_all([one(m.frequency_hz, m.damping_ratio) for m in modes])

    return build


def _each_vtol(single: str):
    def build(modes: Sequence[TargetMode], p: Mapping) -> ImpulseSequence:
        one, convolve_all = _numeric("closed_form", single), _numeric("closed_form", "convolve_all")
        return convolve_all([one(m.frequency_hz, m.damping_ratio, p["vtol"]) for m in modes])

    return build


def si_ranges(modes: Sequence[TargetMode], vtol: float, insensitivity: float):
    """Each mode's SI range: its band, or +/- insensitivity around its frequency."""
    out = []
    for m in modes:
        lo, hi = m.band_hz or (
            m.frequency_hz * (1 - insensitivity),
            m.frequency_hz * (1 + insensitivity),
        )
        out.append(_numeric("si", "FrequencyRange")(lo, hi, m.damping_ratio, vtol))
    return out


def _si(modes: Sequence[TargetMode], p: Mapping) -> ImpulseSequence:
    return _numeric("si", "si_shaper")(si_ranges(modes, p["vtol"], p["insensitivity"]))


def _sma(modes: Sequence[TargetMode], p: Mapping) -> ImpulseSequence:
    amp = [m for m in modes if m.role == "amplify"]
    sup = [m for m in modes if m.role == "suppress"]
    if len(amp) != 1:
        raise ValueError("modes: SMA amplifies exactly one mode (mark it with role amplify)")
    if not sup:
        raise ValueError("modes: SMA needs at least one mode to suppress")
    a = amp[0] if amp[0].bound is not None or p["va"] is None else _bounded(amp[0], p["va"])
    sup = [m if m.bound is not None else _bounded(m, p["vj"]) for m in sup]
    return _numeric("sma", "sma_shaper")(sup, a, p["ka"])


def _bounded(m: TargetMode, bound: float) -> TargetMode:
    target = _numeric("target", "TargetMode")
    return target(m.frequency_hz, m.damping_ratio, m.role, bound, m.band_hz)


SHAPER_TYPES: dict[str, ShaperType] = {
    t.name: t
    for t in [
        ShaperType(
            "zv",
            "ZV",
            "zero vibration, 0.5 period",
            (),
            _each("zv_shaper"),
            per_mode=True,
            recommend=True,
        ),
        ShaperType(
            "zvd",
            "ZVD",
            "ZV + zero derivative, 1 period",
            (),
            _each("zvd_shaper"),
            per_mode=True,
            recommend=True,
        ),
        ShaperType(
            "zvdd",
            "ZVDD",
            "second derivative too, 1.5 periods",
            (),
            _each("zvdd_shaper"),
            per_mode=True,
        ),
        ShaperType(
            "ei",
            "EI",
            "extra insensitive, V(f) = V_tol, 1 period",
            (VTOL,),
            _each_vtol("ei_shaper"),
            per_mode=True,
            recommend=True,
        ),
        ShaperType(
            "ei2",
            "2-hump EI",
            "two humps of V_tol, 1.5 periods",
            (VTOL,),
            _each_vtol("ei2_shaper"),
            per_mode=True,
            recommend=True,
        ),
        ShaperType(
            "ei3",
            "3-hump EI",
            "three humps of V_tol, 2 periods",
            (VTOL,),
            _each_vtol("ei3_shaper"),
            per_mode=True,
            recommend=True,
        ),
        ShaperType(
            "umzv",
            "UM-ZV",
            "unity magnitude +1-1+1, 1/3 period",
            (),
            _each("umzv_shaper"),
            per_mode=True,
        ),
        ShaperType(
            "ummv", "UM-MV", "unity magnitude, amplifies f (300 %)", (), _each("ummv_shaper")
        ),  # fmt: skip
        ShaperType(
            "si",
            "SI",
            "V <= V_tol over a band around each mode",
            (VTOL, INSENSITIVITY),
            _si,
            bands=True,
            recommend=True,
            searched=True,
        ),  # fmt: skip
        ShaperType(
            "sma",
            "SMA",
            "suppress modes, amplify one",
            (VA, VJ, KA),
            _sma,
            roles=True,
            searched=True,
        ),  # fmt: skip
    ]
}

# A BCB move as a sequence: not an input shaper (its amplitudes sum to 0), so not a row.
MOVE_PARAMS = (
    Param("distance", None, 0.0, 100.0, "move distance, m"),
    Param("accel", 1.0, 0.0, 100.0, "acceleration, m/s^2"),
    Param("v_max", 0.33, 0.0, 100.0, "maximum velocity, m/s"),
)


def shaper_type(name: str) -> ShaperType:
    key = name.strip().lower() if isinstance(name, str) else name
    if key not in SHAPER_TYPES:
        raise ValueError(
            f"type: unknown shaper type {name!r}; choose from {', '.join(SHAPER_TYPES)}"
        )
    return SHAPER_TYPES[key]


def design_shaper(
    name: str, modes: Sequence[TargetMode], params: Mapping[str, object] | None = None
) -> ImpulseSequence:
    """Table row `name` designed for modes with params (the uniform entry point)."""
    return shaper_type(name).design(modes, params)


# -- spec strings (the edges) -----------------------------------------------------------
MAX_SPEC_MODES = 8


_ASCII_NUMBER = re.compile(r"[+-]?([0-9]+\.?[0-9]*|\.[0-9]+)([eE][+-]?[0-9]+)?")


def _num(text: str, what: str) -> float:
    # plain ASCII decimals only: float() also reads '٠.٤' (Arabic-Indic digits), '1_0'
    # and 'infinity', none of which a user means in a spec
    if not _ASCII_NUMBER.fullmatch(text.strip()):
        raise ValueError(f"{what} must be a number, got {text!r}")
    try:
        value = float(text)
    except ValueError:
        raise ValueError(f"{what} must be a number, got {text!r}") from None
    if not math.isfinite(value):
        raise ValueError(f"{what} must be finite, got {text!r}")
    return value


def _fmt(x: float) -> str:
    return repr(float(x)) if float(x) != int(x) else str(int(x))


def _parse_mode(item: str, st: ShaperType) -> TargetMode:
    item = item.strip()
    role = "suppress"
    if item.startswith("+"):
        if not st.roles:
            raise ValueError(f"'+' (amplify) is for SMA only, got {item!r}")
        role, item = "amplify", item[1:]
    f, _, z = item.partition("@")
    zeta = _num(z, "damping ratio") if z else 0.0
    lo, sep, hi = f.partition("-")
    if sep and lo:
        if not st.bands:
            raise ValueError(f"a band LO-HI is for SI only, got {item!r}")
        band = (_num(lo, "band low"), _num(hi, "band high"))
        target = _numeric("target", "TargetMode")
        return target(0.5 * (band[0] + band[1]), zeta, role, None, band)
    return _numeric("target", "TargetMode")(_num(f, "mode frequency"), zeta, role)


def parse_design(text: str) -> tuple[ShaperType, list[TargetMode], dict[str, float | None]]:
    """One spec factor -> (row, modes, checked params)."""
    name, _, rest = text.strip().partition(":")
    st = shaper_type(name)
    modes: list[TargetMode] = []
    params: dict[str, object] = {}
    for part in rest.split(":") if rest else []:
        if "=" in part:
            k, v = part.split("=", 1)
            params[k.strip().lower()] = _num(v.strip(), k.strip())
        elif modes:
            raise ValueError(
                f"{st.name}: give the modes once, then KEY=VALUE (damping is HZ@ZETA), "
                f"got {part!r}; grammar {st.grammar}"
            )
        elif part.strip():
            items = part.split(",")
            if len(items) > MAX_SPEC_MODES:  # one factor per mode: 2^n impulses for a ZV
                raise ValueError(f"{st.name}: at most {MAX_SPEC_MODES} modes, got {len(items)}")
            modes = [_parse_mode(item, st) for item in items]
    if not modes:
        raise ValueError(f"{st.name} needs modes: {st.grammar}")
    return st, modes, st.checked_params(params)


def to_spec(
    name: str, modes: Sequence[TargetMode], params: Mapping[str, object] | None = None
) -> str:
    """The canonical spec of a design; parse_design() gives it back."""
    st = shaper_type(name)
    checked = st.checked_params(params)
    items = []
    for m in modes:
        if m.bound is not None:
            raise ValueError("a per-mode bound has no spec form; set va / vj instead")
        head = "+" if m.role == "amplify" else ""
        f = f"{_fmt(m.band_hz[0])}-{_fmt(m.band_hz[1])}" if m.band_hz else _fmt(m.frequency_hz)
        z = f"@{_fmt(m.damping_ratio)}" if m.damping_ratio else ""
        items.append(head + f + z)
    keys = [
        f"{p.name}={_fmt(checked[p.name])}"
        for p in st.params
        if checked[p.name] is not None and checked[p.name] != p.default
    ]
    return ":".join([st.name, ",".join(items), *keys])


def _parse_move(rest: str) -> ImpulseSequence:
    got = _move_params(rest)
    return _numeric("trapezoid", "trapezoid_shaper")(got["distance"], got["accel"], got["v_max"])


def _move_params(rest: str) -> dict[str, float]:
    """A trapezoid factor's KEY=VALUE parts, checked, defaults filled in."""
    vals: dict[str, float] = {}
    for part in rest.split(":") if rest else []:
        k, sep, v = part.partition("=")
        if not sep:
            raise ValueError("trapezoid takes KEY=VALUE only: trapezoid:distance=1.2[:accel=1]")
        vals[k.strip().lower()] = _num(v, k.strip())
    names = {p.name: p for p in MOVE_PARAMS}
    for k in vals:
        if k not in names:
            raise ValueError(f"{k}: trapezoid takes {', '.join(names)}")
    if "distance" not in vals:
        raise ValueError("trapezoid needs distance: trapezoid:distance=M[:accel=A][:v_max=V]")
    return {p.name: p.check(vals.get(p.name)) for p in MOVE_PARAMS}


MAX_SPEC_CHARS = 4000
MAX_SPEC_IMPULSES = 1000  # after every convolution: '*' multiplies impulse counts
MAX_DURATION_S = 120.0  # longer than any crane move's shaping needs


def check_size(seq: ImpulseSequence, what: str = "a shaper") -> ImpulseSequence:
    """ValueError unless seq has at most MAX_SPEC_IMPULSES impulses and MAX_DURATION_S."""
    if seq.n > MAX_SPEC_IMPULSES:
        raise ValueError(f"{what} has at most {MAX_SPEC_IMPULSES} impulses, got {seq.n}")
    if seq.duration > MAX_DURATION_S:
        raise ValueError(f"{what} lasts at most {MAX_DURATION_S:g} s, got {seq.duration:.3g} s")
    return seq


def parse_spec(spec: str) -> ImpulseSequence:
    """A spec string (see module doc) -> ImpulseSequence; '*' convolves factors."""
    if not isinstance(spec, str) or not spec.strip():
        raise ValueError("a shaper spec must be a non-empty string, e.g. 'zv:0.41'")
    if len(spec) > MAX_SPEC_CHARS:
        raise ValueError(f"a shaper spec is at most {MAX_SPEC_CHARS} characters")
    impulse = _numeric("sequence", "ImpulseSequence").impulse
    if spec.strip().lower() in ("none", "off", "impulse"):
        return impulse()
    out = impulse()
    for factor in spec.split("*"):
        name, _, rest = factor.strip().partition(":")
        if name.strip().lower() == "trapezoid":
            part = _parse_move(rest)
        else:
            st, modes, params = parse_design(factor)
            part = st.design(modes, params)
        if out.n * part.n > MAX_SPEC_IMPULSES**2:
            raise ValueError(f"a spec makes at most {MAX_SPEC_IMPULSES} impulses")
        out = check_size(out.convolve(part), "a spec")
    return out


def spec_design(spec: str | None) -> list[dict] | None:
    """What a spec designs, factor by factor, without designing it: [{type, label, modes,
    params}] ('trapezoid' factors give their move as params; 'none' gives []), or None
    when `spec` is not a spec (a label such as 'custom')."""
    if not isinstance(spec, str) or not spec.strip() or len(spec) > MAX_SPEC_CHARS:
        return None
    if spec.strip().lower() in ("none", "off", "impulse"):
        return []
    out = []
    try:
        for factor in spec.split("*"):
            name, _, rest = factor.strip().partition(":")
            if name.strip().lower() == "trapezoid":
                out.append({"type": "trapezoid", "label": "trapezoid", "modes": [],
                            "params": _move_params(rest)})  # fmt: skip
                continue
            st, modes, params = parse_design(factor)
            out.append({
                "type": st.name, "label": st.label,
                "modes": [{"frequency_hz": m.frequency_hz, "damping_ratio": m.damping_ratio,
                           "role": m.role, "band_hz": list(m.band_hz) if m.band_hz else None}
                          for m in modes],
                "params": {k: v for k, v in params.items() if v is not None},
            })  # fmt: skip
    except ValueError:
        return None
    return out


def describe(
    name: str, modes: Sequence[TargetMode], params: Mapping[str, object] | None = None
) -> str:
    """A short human label: 'ZV 0.3842, 0.4538 Hz', 'SI 0.38 Hz@0.065 +/-10 %, V_tol 5 %'."""
    st = shaper_type(name)
    checked = st.checked_params(params)

    def one(m: TargetMode) -> str:
        f = f"{m.band_hz[0]:.4g}-{m.band_hz[1]:.4g}" if m.band_hz else f"{m.frequency_hz:.4f}"
        return (
            ("+" if m.role == "amplify" else "")
            + f
            + (f"@{m.damping_ratio:.3g}" if m.damping_ratio else "")
        )

    keys = [
        f"{p.name} {100 * v:.3g} %" if p.percent else f"{p.name} {v:g}"
        for p in st.params
        if (v := checked[p.name]) is not None
    ]
    return f"{st.label} {', '.join(one(m) for m in modes)} Hz" + (
        f" ({', '.join(keys)})" if keys else ""
    )
