"""Input shapers: impulse sequences, their residual vibration, closed-form and
optimized designs, and a streaming filter. Pure math: numpy and scipy only.

Names load on first use (PEP 562): the shaper table and the spec grammar read without
numpy, so `dualhoist --help` pays for none of it; a design imports what it computes with.
"""

from __future__ import annotations

from importlib import import_module
from typing import TYPE_CHECKING

# public name -> the submodule that defines it
_WHERE = {
    **dict.fromkeys(
        ("convolve_all", "ei2_shaper", "ei3_shaper", "ei_shaper", "ummv_shaper",
         "umzv_shaper", "zv_shaper", "zvd_shaper", "zvdd_shaper"), "closed_form"),
    **dict.fromkeys(
        ("MAX_DURATION_S", "MAX_SPEC_IMPULSES", "SHAPER_TYPES", "Param", "ShaperType",
         "check_size", "describe", "design_shaper", "parse_design", "parse_spec",
         "shaper_type", "si_ranges", "spec_design", "to_spec"), "registry"),
    "ImpulseSequence": "sequence",
    "FrequencyRange": "si",
    "si_shaper": "si",
    "sma_design": "sma",
    "sma_shaper": "sma",
    "StreamingShaper": "streaming",
    "TargetMode": "target",
    **dict.fromkeys(
        ("bcb_timing", "half_bcb_shaper", "total_shaper", "total_shaper_factor",
         "trapezoid_shaper"), "trapezoid"),
    **dict.fromkeys(("insensitivity", "residual_vibration", "sensitivity_curve"), "vibration"),
}  # fmt: skip

__all__ = [
    "MAX_DURATION_S",
    "MAX_SPEC_IMPULSES",
    "check_size",
    "SHAPER_TYPES",
    "FrequencyRange",
    "ImpulseSequence",
    "Param",
    "ShaperType",
    "TargetMode",
    "StreamingShaper",
    "bcb_timing",
    "convolve_all",
    "describe",
    "spec_design",
    "design_shaper",
    "ei2_shaper",
    "ei3_shaper",
    "ei_shaper",
    "half_bcb_shaper",
    "insensitivity",
    "parse_design",
    "parse_spec",
    "residual_vibration",
    "sensitivity_curve",
    "shaper_type",
    "si_ranges",
    "si_shaper",
    "sma_design",
    "sma_shaper",
    "to_spec",
    "total_shaper",
    "total_shaper_factor",
    "trapezoid_shaper",
    "ummv_shaper",
    "umzv_shaper",
    "zv_shaper",
    "zvd_shaper",
    "zvdd_shaper",
]


def __getattr__(name: str):
    where = _WHERE.get(name)
    if where is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(import_module(f"{__name__}.{where}"), name)
    globals()[name] = value  # later lookups skip this hook
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_WHERE))


if TYPE_CHECKING:
    from .closed_form import (
        convolve_all,
        ei2_shaper,
        ei3_shaper,
        ei_shaper,
        ummv_shaper,
        umzv_shaper,
        zv_shaper,
        zvd_shaper,
        zvdd_shaper,
    )
    from .registry import (
        MAX_DURATION_S,
        MAX_SPEC_IMPULSES,
        SHAPER_TYPES,
        Param,
        ShaperType,
        check_size,
        describe,
        design_shaper,
        parse_design,
        parse_spec,
        shaper_type,
        si_ranges,
        spec_design,
        to_spec,
    )
    from .sequence import ImpulseSequence
    from .si import FrequencyRange, si_shaper
    from .sma import sma_design, sma_shaper
    from .streaming import StreamingShaper
    from .target import TargetMode
    from .trapezoid import (
        bcb_timing,
        half_bcb_shaper,
        total_shaper,
        total_shaper_factor,
        trapezoid_shaper,
    )
    from .vibration import insensitivity, residual_vibration, sensitivity_curve
