"""Input shapers: impulse sequences, their residual vibration, closed-form and
optimized designs, and a streaming filter. Pure math: numpy and scipy only."""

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
