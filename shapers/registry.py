"""The shaper table: one row per type. The CLI, the REST schema and the panel read it.

Also parses the compact spec strings accepted wherever a shaper is asked for:
  zv:0.41            ZV at 0.41 Hz           zv:0.41:0.05    with zeta = 0.05
  ei:0.4:0.05        EI at 0.4 Hz, V_tol 5 % (ei:F[:VTOL[:ZETA]])
  zv:0.38*zv:0.79    convolved multi-mode
  si:0.34-0.42@0.065,0.75-0.83@0.03:0.05   SI ranges LO-HI[@ZETA], then V_tol
  sma:0.45@0.65:0.38,0.79                  SMA: amplify F[@VA], suppress F[@VJ],...
  trapezoid:1.2:1.0:0.33                   BCB of 1.2 m at 1 m/s^2, 0.33 m/s
  @design.json                             times and amplitudes from a file
Named keys work too: zv:0.41:zeta=0.05, sma:0.45:0.38,0.79:ka=1.2
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from .closed_form import (
    ei2_shaper,
    ei3_shaper,
    ei_shaper,
    ummv_shaper,
    umzv_shaper,
    zv_shaper,
    zvd_shaper,
    zvdd_shaper,
)
from .sequence import ImpulseSequence
from .si import FrequencyRange, si_shaper
from .sma import Mode, sma_shaper
from .trapezoid import trapezoid_shaper


@dataclass(frozen=True)
class ShaperType:
    name: str
    label: str
    family: str  # "single" (one mode), "ei" (one mode + V_tol), "si", "sma", "move"
    build: Callable[..., ImpulseSequence]
    about: str


SHAPER_TYPES: dict[str, ShaperType] = {
    t.name: t
    for t in [
        ShaperType("zv", "ZV", "single", zv_shaper, "zero vibration, 0.5 period"),
        ShaperType("zvd", "ZVD", "single", zvd_shaper, "ZV + zero derivative, 1 period"),
        ShaperType("zvdd", "ZVDD", "single", zvdd_shaper, "second derivative too, 1.5 periods"),
        ShaperType("ei", "EI", "ei", ei_shaper, "extra insensitive, V(f) = V_tol, 1 period"),
        ShaperType("ei2", "2-hump EI", "ei", ei2_shaper, "two humps of V_tol, 1.5 periods"),
        ShaperType("ei3", "3-hump EI", "ei", ei3_shaper, "three humps of V_tol, 2 periods"),
        ShaperType("umzv", "UM-ZV", "single", umzv_shaper, "unity magnitude +1-1+1, 1/3 period"),
        ShaperType("ummv", "UM-MV", "single", ummv_shaper, "unity magnitude, amplifies f (300 %)"),
        ShaperType("si", "SI", "si", si_shaper, "V <= V_tol over frequency ranges"),
        ShaperType("sma", "SMA", "sma", sma_shaper, "suppress modes, amplify one"),
        ShaperType("trapezoid", "Trapezoid", "move", trapezoid_shaper, "a BCB move"),
    ]
}


def _num(text: str, what: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise ValueError(f"{what} must be a number, got {text!r}") from None
    return value


def _split_args(parts: list[str]) -> tuple[list[str], dict[str, str]]:
    pos, keys = [], {}
    for p in parts:
        if "=" in p:
            k, v = p.split("=", 1)
            keys[k.strip().lower()] = v.strip()
        elif keys:
            raise ValueError(f"positional argument {p!r} after a key=value one")
        else:
            pos.append(p.strip())
    return pos, keys


def _pick(pos: list[str], keys: dict[str, str], names: list[str], defaults: dict) -> dict:
    if len(pos) > len(names):
        raise ValueError(f"too many arguments: expected at most {', '.join(names)}")
    out = dict(defaults)
    for name, value in zip(names, pos, strict=False):
        out[name] = value
    for k, v in keys.items():
        if k not in names:
            raise ValueError(f"unknown key {k!r}; this type takes {', '.join(names)}")
        out[k] = v
    return out


def parse_ranges(text: str, zeta: float, v_tol: float) -> list[FrequencyRange]:
    """'0.34-0.42@0.065,0.75-0.83' -> FrequencyRange list."""
    out = []
    for item in text.split(","):
        rng, _, z = item.partition("@")
        lo, sep, hi = rng.partition("-")
        if not sep:
            raise ValueError(f"an SI range is LO-HI[@ZETA], got {item!r}")
        out.append(
            FrequencyRange(
                _num(lo, "range low"),
                _num(hi, "range high"),
                _num(z, "range zeta") if z else zeta,
                v_tol,
            )
        )
    return out


def parse_modes(text: str, zeta: float) -> list[Mode]:
    """'0.38,0.79@0.05' -> Mode list (F[@BOUND])."""
    out = []
    for item in text.split(","):
        f, _, b = item.partition("@")
        out.append(Mode(_num(f, "mode frequency"), zeta, _num(b, "mode bound") if b else None))
    return out


def parse_factor(text: str) -> ImpulseSequence:
    text = text.strip()
    if text.startswith("@"):
        path = Path(text[1:])
        try:
            data = json.loads(path.read_text())
        except OSError as exc:
            raise ValueError(f"cannot read shaper file {path}: {exc.strerror}") from None
        except json.JSONDecodeError as exc:
            raise ValueError(f"shaper file {path} is not JSON: {exc.msg}") from None
        return ImpulseSequence.from_dict(data)
    name, _, rest = text.partition(":")
    name = name.strip().lower()
    if name not in SHAPER_TYPES:
        raise ValueError(f"unknown shaper type {name!r}; choose from {', '.join(SHAPER_TYPES)}")
    st = SHAPER_TYPES[name]
    pos, keys = _split_args(rest.split(":") if rest else [])
    if st.family == "single":
        a = _pick(pos, keys, ["freq", "zeta"], {"zeta": "0"})
        if "freq" not in a:
            raise ValueError(f"{name} needs a frequency: {name}:HZ")
        return st.build(_num(a["freq"], "freq"), _num(a["zeta"], "zeta"))
    if st.family == "ei":
        a = _pick(pos, keys, ["freq", "vtol", "zeta"], {"vtol": "0.05", "zeta": "0"})
        if "freq" not in a:
            raise ValueError(f"{name} needs a frequency: {name}:HZ[:VTOL[:ZETA]]")
        return st.build(_num(a["freq"], "freq"), _num(a["zeta"], "zeta"), _num(a["vtol"], "vtol"))
    if st.family == "si":
        a = _pick(pos, keys, ["ranges", "vtol", "zeta"], {"vtol": "0.05", "zeta": "0"})
        if "ranges" not in a:
            raise ValueError("si needs ranges: si:LO-HI[@ZETA][,LO-HI...][:VTOL]")
        return si_shaper(
            parse_ranges(a["ranges"], _num(a["zeta"], "zeta"), _num(a["vtol"], "vtol"))
        )
    if st.family == "sma":
        a = _pick(pos, keys, ["amplify", "suppress", "zeta", "ka"], {"zeta": "0", "ka": "1"})
        if "amplify" not in a or "suppress" not in a:
            raise ValueError("sma needs sma:AMP_HZ[@VA]:SUP_HZ[@VJ][,SUP_HZ...]")
        z = _num(a["zeta"], "zeta")
        amp = parse_modes(a["amplify"], z)
        if len(amp) != 1:
            raise ValueError("sma amplifies exactly one mode")
        return sma_shaper(parse_modes(a["suppress"], z), amp[0], _num(a["ka"], "ka"))
    a = _pick(pos, keys, ["distance", "accel", "vmax"], {"accel": "1.0", "vmax": "0.33"})
    if "distance" not in a:
        raise ValueError("trapezoid needs trapezoid:DISTANCE[:ACCEL[:VMAX]]")
    return trapezoid_shaper(
        _num(a["distance"], "distance"), _num(a["accel"], "accel"), _num(a["vmax"], "vmax")
    )


def parse_spec(spec: str) -> ImpulseSequence:
    """A spec string (see module doc) -> ImpulseSequence; '*' convolves factors."""
    if not isinstance(spec, str) or not spec.strip():
        raise ValueError("a shaper spec must be a non-empty string, e.g. 'zv:0.41'")
    if spec.strip().lower() in ("none", "off", "impulse"):
        return ImpulseSequence.impulse()
    out = ImpulseSequence.impulse()
    for factor in spec.split("*"):
        out = out.convolve(parse_factor(factor))
    return out
