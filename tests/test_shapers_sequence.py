"""The impulse-sequence type, the trapezoid, and the streaming filter."""

import json

import numpy as np
import pytest

from shapers import (
    ImpulseSequence,
    StreamingShaper,
    bcb_timing,
    half_bcb_shaper,
    residual_vibration,
    total_shaper,
    total_shaper_factor,
    trapezoid_shaper,
    umzv_shaper,
    zv_shaper,
)


def test_validation_errors_are_clear():
    with pytest.raises(ValueError, match="increasing"):
        ImpulseSequence([0.0, 2.0, 1.0], [0.3, 0.3, 0.4])
    with pytest.raises(ValueError, match="t = 0"):
        ImpulseSequence([0.5, 1.0], [0.5, 0.5])
    with pytest.raises(ValueError, match="finite"):
        ImpulseSequence([0.0, np.nan], [0.5, 0.5])
    with pytest.raises(ValueError, match="finite"):
        ImpulseSequence([0.0, 1.0], [0.5, np.inf])
    with pytest.raises(ValueError, match="entries"):
        ImpulseSequence([0.0, 1.0], [1.0])


def test_immutable():
    s = zv_shaper(0.4)
    with pytest.raises(ValueError):
        s.times[0] = 3.0
    with pytest.raises(AttributeError):
        s.times = np.zeros(2)


def test_convolution_merges_and_multiplies_v():
    a, b = zv_shaper(0.4), zv_shaper(0.4)
    c = a.convolve(b)
    # [0, T/2] + [0, T/2] -> 0, T/2 (merged, twice), T
    assert c.n == 3
    np.testing.assert_allclose(c.amplitudes, [0.25, 0.5, 0.25])
    f = np.linspace(0.05, 2, 50)
    x, y = zv_shaper(0.38), umzv_shaper(0.79)
    np.testing.assert_allclose(
        residual_vibration(x.convolve(y), f),
        residual_vibration(x, f) * residual_vibration(y, f),
        atol=1e-12,
    )
    assert x.convolve(y).duration == pytest.approx(x.duration + y.duration)


def test_normalize_and_json_round_trip():
    s = ImpulseSequence([0.0, 1.0, 2.5], [2.0, 1.0, 1.0])
    n = s.normalized()
    assert n.gain == pytest.approx(1.0)
    back = ImpulseSequence.from_json(n.to_json())
    assert back == n
    assert json.loads(n.to_json())["duration_s"] == pytest.approx(2.5)
    with pytest.raises(ValueError):
        ImpulseSequence([0.0, 1.0], [1.0, -1.0]).normalized()


def test_apply_on_grid_equals_shifted_sum():
    dt = 0.01
    s = ImpulseSequence([0.0, 0.05, 0.2], [0.5, 0.3, 0.2])
    u = np.random.default_rng(0).normal(size=300)
    y = s.apply(u, dt)
    ref = 0.5 * u + 0.3 * np.r_[np.zeros(5), u[:-5]] + 0.2 * np.r_[np.zeros(20), u[:-20]]
    np.testing.assert_allclose(y, ref, atol=1e-12)


def test_streaming_equals_offline():
    dt = 0.002
    s = zv_shaper(0.383, 0.05).convolve(umzv_shaper(0.79, 0.01))  # off-grid times
    u = np.cumsum(np.random.default_rng(1).normal(size=4000)) * 1e-3
    f = StreamingShaper(s, dt)
    y = np.array([f.step(x) for x in u])
    np.testing.assert_allclose(y, s.apply(u, dt), rtol=0, atol=1e-13)
    # a step settles to gain after the shaper's duration
    f.reset()
    step = np.array([f.step(1.0) for _ in range(int(s.duration / dt) + 5)])
    assert step[-1] == pytest.approx(s.gain)


def test_bcb_timing_trapezoid_and_triangle():
    tm = bcb_timing(1.2, 1.0, 0.33)
    assert tm.accel_time == pytest.approx(0.33)
    # distance = v (t_a + t_c)
    assert 0.33 * (tm.accel_time + tm.coast_time) == pytest.approx(1.2)
    short = bcb_timing(0.05, 1.0, 0.33)
    assert short.coast_time == 0 and short.accel_time == pytest.approx(np.sqrt(0.05))
    with pytest.raises(ValueError):
        bcb_timing(1.0, -1.0, 0.33)


@pytest.mark.parametrize("distance", [0.05, 0.5, 1.2])
def test_trapezoid_convolved_with_ramp_is_bcb_velocity(distance):
    a, vmax, dt = 1.0, 0.33, 1e-4
    tr = trapezoid_shaper(distance, a, vmax)
    t = np.arange(0, tr.duration + 1.0, dt)
    ramp = a * t
    v = tr.apply(ramp, dt)
    tm = bcb_timing(distance, a, vmax)
    ta, tc = tm.accel_time, tm.coast_time
    expect = np.piecewise(
        t,
        [t < ta, (t >= ta) & (t < ta + tc), (t >= ta + tc) & (t < 2 * ta + tc), t >= 2 * ta + tc],
        [lambda x: a * x, a * ta, lambda x: a * (2 * ta + tc - x), 0.0],
    )
    np.testing.assert_allclose(v, expect, atol=2 * a * dt)
    assert np.trapezoid(v, t) == pytest.approx(distance, rel=1e-3)


def test_half_bcb_peaks_at_200_percent():
    ta = 0.33
    h = half_bcb_shaper(ta)
    f = np.linspace(0.01, 0.99 / ta, 20000)
    v = residual_vibration(h, f)
    assert v.max() == pytest.approx(2.0, abs=1e-6)
    # |1 - e^{i w ta}| = 2 |sin(w ta / 2)|, peak at f = 1/(2 ta)
    assert f[np.argmax(v)] == pytest.approx(1 / (2 * ta), rel=1e-3)


def test_total_shaper_factor_is_product():
    tr, zv = trapezoid_shaper(1.0, 1.0, 0.33), zv_shaper(0.4)
    tot = total_shaper(tr, zv)
    assert tot.n <= tr.n * zv.n
    f = 0.55
    assert total_shaper_factor(tr, zv, f) == pytest.approx(
        float(residual_vibration(tr, f) * residual_vibration(zv, f)), abs=1e-12
    )


def test_streaming_shaper_quiet_only_when_history_is_spent():
    # a +1/-1/+1 shaper's output is 0 between pulses while the last impulse is still due
    from shapers import ImpulseSequence, StreamingShaper

    s = StreamingShaper(ImpulseSequence([0.0, 0.5, 1.0], [1.0, -1.0, 1.0]), 0.01)
    assert s.quiet
    outs = [s.step(1.0) for _ in range(10)] + [s.step(0.0) for _ in range(60)]
    assert outs[-1] == 0.0 and not s.quiet  # silent now, yet the t = 1 s impulse is pending
    rest = [s.step(0.0) for _ in range(60)]
    assert max(rest) == pytest.approx(1.0)  # it came: the unit step's 3rd copy
    for _ in range(110):
        s.step(0.0)
    assert s.quiet


def test_a_retuned_streaming_shaper_acts_as_if_it_had_always_been_the_new_one():
    from shapers import StreamingShaper, parse_spec

    h = 0.001
    a, b = parse_spec("zv:0.4"), parse_spec("zv:0.5*zv:0.3")  # b is twice as long
    u = np.concatenate([np.linspace(0, 0.33, 330), np.full(3000, 0.33), np.linspace(0.33, 0, 331)])
    kept = StreamingShaper(a, h, history_s=2 * b.duration)
    fresh = StreamingShaper(b, h)
    for x in u[:2000]:
        kept.step(x)
        fresh.step(x)
    kept.retune(b)  # mid-cruise
    rest = np.concatenate([u[2000:], np.zeros(6000)])  # past the kept 5.3 s of history
    out_kept = [kept.step(x) for x in rest]
    out_fresh = [fresh.step(x) for x in rest]
    np.testing.assert_allclose(out_kept, out_fresh, atol=1e-12)
    assert kept.quiet and kept.empty  # the whole history is spent: zeros change nothing
    # a retune past the kept history: the oldest sample stands in, a steady input stays
    short = StreamingShaper(a, h)  # keeps 1.25 s; the input has run 4 s
    for x in np.full(4000, 0.33):
        short.step(x)
    short.retune(b)
    assert [short.step(0.33) for _ in range(5)] == pytest.approx([0.33] * 5, abs=1e-12)
