"""The C fast path against the Python-stepped closed loop.

Tolerance: none, the results must be bit-identical. Both plants are double
precision and the C plant (sim/csrc) repeats the Python plant's arithmetic
operation by operation in the same order; IEEE-754 rounds each operation the
same way in both (C11 mode compiles with -ffp-contract=off, so no fused
multiply-adds; the x86-64 baseline has none anyway), tanh and pow are the
same libm calls, and the firmware is the same float32 C code, reached through
the same double->float conversions cffi applies. So every voltage, force and
plant sample is compared with array_equal; a difference of one rounding
means the two loops no longer do the same thing.
"""
import numpy as np
import pytest

import sim.closed_loop
import sim.fastsim
from bindings.firmware import ParameterError
from sim.boucwen import BoucWenDamper
from sim.closed_loop import MODES, run
from sim.fastsim import run_fast
from sim.quarter_car import QuarterCarParams
from sim.roads import RandomRoad
from sim.scenario import Scenario, SensorModel

NOISY = SensorModel(accel_noise_rms=0.05, accel_lsb=0.01, seed=7)


def assert_identical(a, b):
    assert a.record.keys() == b.record.keys()
    for key in a.record:
        np.testing.assert_array_equal(a.record[key], b.record[key], err_msg=key)
    np.testing.assert_array_equal(a.voltages, b.voltages)
    np.testing.assert_array_equal(a.forces, b.forces)
    np.testing.assert_array_equal(a.fc, b.fc)  # NaN in the same places counts as equal
    assert a.metrics == b.metrics


@pytest.fixture(scope="module")
def class_c_noisy():
    """The issue's case: 10 s on class C at 20 m/s, noisy quantised sensors."""
    return Scenario(road=RandomRoad("C", 20.0, duration=10.0, seed=3), sensors=NOISY)


@pytest.mark.parametrize("mode", MODES)
def test_every_mode_is_bit_identical_to_the_python_loop(class_c_noisy, mode):
    assert_identical(run(class_c_noisy, mode), run_fast(class_c_noisy, mode))


def test_the_equivalence_is_not_vacuous(class_c_noisy):
    """The semi-active run really switches voltage, and both the noise and the
    plant parameters reach the C run (a change moves its result)."""
    fast = run_fast(class_c_noisy, "semi-active")
    assert np.unique(fast.voltages).size > 100 and fast.voltages.max() > 1.0
    quiet = run_fast(Scenario(road=class_c_noisy.road), "semi-active")
    assert not np.array_equal(quiet.voltages, fast.voltages)
    heavy = Scenario(road=class_c_noisy.road, sensors=NOISY, car=QuarterCarParams(m2=300.0))
    assert run_fast(heavy, "semi-active").metrics["rms_body_accel"] != fast.metrics["rms_body_accel"]


@pytest.mark.parametrize("mode", ["passive", "semi-active", "skyhook"])
def test_replace_layout_stroke_sensor_no_friction_identical(mode):
    """The other branches: c2 replaced (passive is a linear damper), a noisy
    quantised stroke sensor in the estimator, friction off, a biased sensor."""
    sc = Scenario(road=RandomRoad("D", 15.0, duration=3.0, seed=5),
                  car=QuarterCarParams(layout="replace", friction=False),
                  sensors=SensorModel(body_bias=0.2, accel_noise_rms=0.05, accel_lsb=0.01,
                                      stroke_noise_rms=2e-4, stroke_lsb=1e-4, seed=2),
                  stroke_sensor=True)
    assert_identical(run(sc, mode), run_fast(sc, mode))


def test_unlagged_sign_branch_identical():
    """branch_tau = xdd_eps = 0: the paper's bare sgn(xdd) switch (no branch state)."""
    sc = Scenario(road=RandomRoad("C", 20.0, duration=2.0, seed=1), branch_xdd_eps=0.0,
                  branch_tau=0.0, discard=0.5)
    assert_identical(run(sc, "semi-active"), run_fast(sc, "semi-active"))


def test_boucwen_plant_identical_on_a_short_run():
    sc = Scenario(road=RandomRoad("C", 20.0, duration=0.5, seed=3), plant_damper="boucwen",
                  sensors=NOISY, discard=0.1)
    py, fast = run(sc, "semi-active"), run_fast(sc, "semi-active")
    assert np.abs(fast.record["fd"]).max() > 100.0  # the damper is working
    assert_identical(py, fast)


def test_boucwen_preload_identical(monkeypatch):
    """Spencer's full k1*(x - x0): a -71.5 N rest force carried as fd_rest."""
    def preloaded(scenario, mode):
        return BoucWenDamper(preload=True)
    monkeypatch.setattr(sim.closed_loop, "plant_damper", preloaded)
    monkeypatch.setattr(sim.fastsim, "plant_damper", preloaded)
    sc = Scenario(road=RandomRoad("C", 20.0, duration=0.3, seed=3), plant_damper="boucwen",
                  discard=0.1)
    py, fast = run(sc, "mr-vmax"), run_fast(sc, "mr-vmax")
    assert fast.record["fd"][0] == pytest.approx(-500.0 * 0.143)
    assert_identical(py, fast)


def test_firmware_refuses_a_bad_ecu_parameter():
    sc = Scenario(road=RandomRoad(duration=2.0), ecu={"vlaw.vmax": -1.0})
    with pytest.raises(ParameterError) as err:
        run_fast(sc, "semi-active")
    assert err.value.parameter == "vlaw.vmax"


def test_bad_mode_and_too_stiff_friction_are_refused():
    with pytest.raises(ValueError, match="unknown mode"):
        run_fast(Scenario(), "semiactive")
    stiff = Scenario(car=QuarterCarParams(v_eps=1e-4), substeps=1)
    with pytest.raises(ValueError, match="too stiff"):
        run_fast(stiff, "passive")
