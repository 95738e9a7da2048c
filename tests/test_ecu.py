"""The ECU step: estimator, composition of the laws, and safety of outputs."""
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import reference_model as ref
from bindings import firmware as fw
from bindings._mrsusp import lib

DT = 1e-3


def quarter_car_like(n, seed=0):
    """Body and wheel accelerations with the body (1.2 Hz) and wheel (11 Hz)
    modes, plus broadband noise: enough to switch every branch."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) * DT
    body = 1.5 * np.sin(2 * np.pi * 1.2 * t) + 0.3 * rng.standard_normal(n)
    wheel = 8.0 * np.sin(2 * np.pi * 11.0 * t + 0.5) + body + 1.0 * rng.standard_normal(n)
    return body, wheel


def test_composition_matches_reference():
    """Estimator states track the float64 reference; each law evaluated on the
    C's own intermediate values gives the C's outputs."""
    ecu = fw.Ecu()
    p = ecu.params
    r = ref.EcuRef(p)
    body, wheel = quarter_car_like(4000)
    v_prev = p["v_failsafe"]
    voltages = []
    for b, w in zip(body, wheel):
        o = ecu.step(b, w)
        r.step(np.float32(b), np.float32(w))
        assert o.body_vel == pytest.approx(r.est.vel[0], rel=2e-3, abs=1e-5)
        assert o.stroke_vel == pytest.approx(r.est.vel[1], rel=2e-3, abs=1e-5)
        assert o.s == pytest.approx(r.smc.s, rel=2e-3, abs=1e-3)
        assert o.fc == pytest.approx(float(ref.smc_law(p["smc"], o.s, o.sdot)), rel=1e-5, abs=1e-3)
        fd = float(ref.damper_force(p["damper"], o.stroke_vel, o.sgn_xdd, v_prev))
        assert o.fd_est == pytest.approx(fd, rel=2e-5, abs=1e-3)
        assert o.voltage == pytest.approx(float(ref.vlaw(p["vlaw"], o.fc, o.fd_est)), abs=1e-5)
        v_prev = o.voltage
        voltages.append(o.voltage)
    voltages = np.array(voltages)
    # the run exercised the law: both clipped ends and values in between
    assert np.any(voltages == 0.0) and np.any(voltages == 2.0)
    assert np.any((voltages > 0.05) & (voltages < 1.95))


def test_bias_does_not_wind_up():
    """A constant accelerometer offset (gravity, bias) must not integrate into
    a velocity: the band-limited integrator has zero DC gain."""
    ecu = fw.Ecu()
    for _ in range(60000):  # 60 s
        o = ecu.step(9.81 + 0.3, 9.81 - 0.2)
    assert abs(o.body_vel) < 1e-4 and abs(o.stroke_vel) < 1e-4
    assert o.voltage == 0.0


def test_velocity_tracks_sine_in_band():
    """At the body mode (1.2 Hz) the estimate has the gain and phase of the
    designed band-limited integrator: s/(s+w_c)^2 against 1/s, i.e. a phase
    lead of 2 atan(f_c/f) (9.5 deg at 1.2 Hz with f_c = 0.1 Hz) and a gain of 1/(1+(f_c/f)^2)."""
    ecu = fw.Ecu()
    fc = ecu.params["est"]["hp_hz"]
    f, n = 1.2, 20000
    t = np.arange(n) * DT
    w = 2 * np.pi * f
    acc = np.cos(w * t)
    vel_true = np.sin(w * t) / w
    est = np.array([ecu.step(a, 0.0).body_vel for a in acc])
    tail = slice(n // 2, n)
    gain = np.std(est[tail]) / np.std(vel_true[tail])
    c = np.corrcoef(est[tail], vel_true[tail])[0, 1]
    assert gain == pytest.approx(1.0 / (1.0 + (fc / f) ** 2), abs=0.01)
    assert math.degrees(math.acos(min(c, 1.0))) == pytest.approx(
        math.degrees(2 * math.atan(fc / f)), abs=1.0)


def test_stroke_sensor_blend_tracks_stroke_rate():
    ecu = fw.Ecu(**{"est.use_stroke": True})
    f, n = 2.0, 6000
    t = np.arange(n) * DT
    w = 2 * np.pi * f
    x = 0.015 * np.sin(w * t)
    xdd = -0.015 * w * w * np.sin(w * t)
    rng = np.random.default_rng(3)
    est = np.array([ecu.step(xdd[k] + 0.5, 0.0, x[k] + 1e-5 * rng.standard_normal()).stroke_vel
                    for k in range(n)])
    true = 0.015 * w * np.cos(w * t)
    err = est[n // 2:] - true[n // 2:]
    assert np.sqrt(np.mean(err ** 2)) < 0.03 * np.max(true)


def test_uninitialised_instance_commands_coil_off():
    p = fw.default_params()
    p.dt = -1.0
    state = fw.ffi.new("mrs_ecu_f32 *")
    assert lib.mrs_ecu_init_f32(state, p) == lib.MRS_ERR_DT
    m = fw.ffi.new("mrs_meas_f32 *", {"body_acc": 5.0, "wheel_acc": -5.0})
    out = fw.ffi.new("mrs_ecu_out_f32 *", {"voltage": 99.0})
    for _ in range(10):
        lib.mrs_ecu_step_f32(state, m, out)
        assert out.voltage == 0.0 and out.flags & lib.MRS_FLAG_NOT_INITIALISED
    lib.mrs_ecu_step_f32(fw.ffi.NULL, m, out)
    assert out.voltage == 0.0


def test_nan_input_gives_failsafe_and_keeps_state():
    ecu = fw.Ecu(v_failsafe=0.5)
    body, wheel = quarter_car_like(500, seed=2)
    for b, w in zip(body, wheel):
        ecu.step(b, w)
    before = ecu._state.est.body.vel
    o = ecu.step(float("nan"), 1.0)
    assert o.voltage == 0.5 and o.flags & lib.MRS_FLAG_INPUT_INVALID
    assert ecu._state.est.body.vel == before
    o = ecu.step(1.0, float("inf"))
    assert o.voltage == 0.5


def test_reset_restores_initial_behaviour():
    a, b = fw.Ecu(), fw.Ecu()
    body, wheel = quarter_car_like(300, seed=4)
    for x, y in zip(body, wheel):
        a.step(x, y)
    a.reset()
    for x, y in zip(body, wheel):
        assert a.step(x, y) == b.step(x, y)


any_float = st.floats(width=32)
extreme = st.sampled_from([0.0, 1e30, -1e30, 3.4e38, -3.4e38, 1e-40, float("nan"), float("inf")])


@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(st.one_of(any_float, extreme), st.one_of(any_float, extreme)),
                min_size=1, max_size=200),
       st.floats(1.0, lib.MRS_ACC_LIMIT_MAX))
def test_voltage_always_finite_within_limits(seq, acc_limit):
    """Any samples, at any accepted plausibility limit (the largest included)."""
    ecu = fw.Ecu(acc_limit=acc_limit)
    for b, w in seq:
        o = ecu.step(b, w)
        assert math.isfinite(o.voltage) and ecu.vmin <= o.voltage <= ecu.vmax
    # and the instance still works after the abuse
    o = ecu.step(0.0, 0.0)
    assert math.isfinite(o.fc) and math.isfinite(o.fd_est)
