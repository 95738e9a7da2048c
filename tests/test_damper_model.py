"""The firmware's MR damper model against the float64 reference, and its F-v
behaviour at the paper's test condition (15 mm, 2 Hz)."""
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import reference_model as ref
from bindings import firmware as fw

# float32 evaluation of a few transcendental functions and sums: relative
# error of a few 1e-7 in each term; 2e-5 relative + 1e-3 N absolute covers the
# worst term (Cb*xd + fy*atan) with a 10x margin.
RTOL, ATOL = 2e-5, 1e-3

speeds = st.floats(-2.0, 2.0, allow_nan=False, width=32)
signs = st.one_of(st.sampled_from([-1.0, 0.0, 1.0]), st.floats(-3.0, 3.0, width=32))
volts = st.floats(0.0, 12.0, allow_nan=False, width=32)


@pytest.mark.parametrize("overrides", [
    {"model": 1},
    {"model": 2},
    # a g(V) that really varies over the coil range, to exercise eq. (2)
    {"model": 2, "g_k2": 3.0, "g_a2": 0.8, "g_i0": 1.0, "g_p": 0.16},
    {"xd0": -0.05},
])
@settings(max_examples=300, deadline=None)
@given(xd=speeds, sg=signs, v=volts)
def test_force_matches_reference(overrides, xd, sg, v):
    d = fw.Damper(**overrides)
    got = float(d.force(xd, sg, v))
    want = float(ref.damper_force(d.params, xd, sg, v))
    assert got == pytest.approx(want, rel=RTOL, abs=ATOL)


def test_batch_equals_scalar_calls():
    d = fw.Damper()
    rng = np.random.default_rng(1)
    xd, sg, v = rng.uniform(-1, 1, 50), rng.choice([-1.0, 1.0], 50), rng.uniform(0, 2, 50)
    batch = d.force(xd, sg, v)
    single = np.array([d.force(a, b, c) for a, b, c in zip(xd, sg, v)]).ravel()
    np.testing.assert_array_equal(batch, single)


def test_eq2_with_printed_constants_equals_eq1():
    """paper-notes: with a2 = 1e-5 the printed g(V) is ~1 over 0..12 V."""
    eq1, eq2 = fw.Damper(model=1), fw.Damper(model=2)
    xd = np.linspace(-0.2, 0.2, 41)
    for v in (0.0, 2.0, 7.0, 12.0):
        np.testing.assert_allclose(eq2.force(xd, 1.0, v), eq1.force(xd, 1.0, v), rtol=1e-4)
    assert eq2.gain(0.0) == pytest.approx(1.0, abs=1e-7)


def sine_test(damper, v, a=0.015, f=2.0, n=2000):
    """One cycle of x = a sin(wt): returns xd, F (sgn(xdd) = -sgn(sin wt))."""
    w = 2 * np.pi * f
    t = np.linspace(0.0, 1.0 / f, n, endpoint=False)
    xd = a * w * np.cos(w * t)
    sg = -np.sign(np.sin(w * t))
    return t, xd, sg, damper.force(xd, sg, v).astype(float)


@pytest.mark.parametrize("model", [1, 2])
def test_force_grows_with_voltage(model):
    d = fw.Damper(model=model)
    peaks = [np.max(sine_test(d, v)[3]) for v in (0.0, 1.0, 2.0, 3.0, 5.0, 7.0)]
    assert np.all(np.diff(peaks) > 1.0), peaks
    # peak piston speed of the test: a w = 0.015 * 4 pi = 0.188 m/s (paper: ~190 mm/s)
    _, xd, _, _ = sine_test(d, 2.0)
    assert np.max(xd) == pytest.approx(0.1885, abs=1e-3)


@pytest.mark.parametrize("v", [1.0, 2.0, 3.0, 5.0, 7.0])
def test_loop_has_eq1_hysteresis(v):
    """The loop's two branches are eq. (1) shifted by +-xd0 in velocity: at
    xd = 0 they differ by (4/pi) fy(V) atan(k(V) xd0), and the loop encloses
    an area of that order; without xd0 the loop collapses to a curve."""
    d = fw.Damper(model=1)
    p = d.params
    t, xd, sg, force = sine_test(d, v)
    gap = float(d.force(0.0, 1.0, v) - d.force(0.0, -1.0, v))
    want = 4 / np.pi * ref.sigmoid(p["fy"], v) * np.arctan(ref.sigmoid(p["k"], v) * p["xd0"])
    assert gap == pytest.approx(want, rel=1e-4)
    assert gap > 1.0
    area = abs(np.trapezoid(force, xd))  # the closed curve's area in the F-v plane
    assert area > 0.2 * gap * np.ptp(xd)
    flat = fw.Damper(model=1, xd0=0.0)
    _, xd0_, _, f0 = sine_test(flat, v)
    assert abs(np.trapezoid(f0, xd0_)) < 1e-3 * area
