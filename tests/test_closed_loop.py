"""The closed loop of plant, sensors and firmware."""
import numpy as np
import pytest

from sim.closed_loop import MODES, PlantSide, run
from sim.roads import RandomRoad
from sim.scenario import Scenario, SensorModel

SHORT = RandomRoad("C", 20.0, duration=4.0, seed=3)


class FlatRoad:
    """No road input at all."""

    def __init__(self, duration):
        self.duration = duration

    def generate(self, dt):
        t = np.arange(int(round(self.duration / dt)) + 1) * dt
        return t, np.zeros_like(t)

    def to_dict(self):
        return {"kind": "flat", "duration": self.duration}


def test_flat_road_stays_at_rest_in_every_mode():
    """No road, accelerometers reading 1 g and a bias: the ECU must not move
    the car (its integrators reject the DC part). At Vmax the model's preload
    f0(V) is ~0.3 N above its 0 V value, a static shift of ~20 um: allowed."""
    sc = Scenario(road=FlatRoad(3.0), sensors=SensorModel(gravity=True, body_bias=0.2, wheel_bias=-0.3))
    for mode in MODES:
        r = run(sc, mode)
        assert np.max(np.abs(r.record["z2"])) < 3e-5, mode
        assert np.max(np.abs(r.record["z2dd"])) < 2e-3, mode
        assert np.all(r.voltages == r.voltages[0]), mode  # nothing to control


def test_active_lowers_body_acceleration_against_passive():
    """paper-notes: the sign of c0 is checked by the active case."""
    passive = run(Scenario(road=SHORT), "passive").metrics
    active = run(Scenario(road=SHORT), "active").metrics
    assert active["rms_body_accel"] < 0.9 * passive["rms_body_accel"]
    flipped = run(Scenario(road=SHORT, ecu={"smc.c0": 5000.0}), "active").metrics
    assert flipped["rms_body_accel"] > passive["rms_body_accel"]


def test_semiactive_voltages_within_limits_and_modes_differ():
    r = run(Scenario(road=SHORT), "semi-active")
    assert np.all((r.voltages >= 0.0) & (r.voltages <= 2.0)) and np.any(r.voltages > 0.0)
    hard = run(Scenario(road=SHORT), "mr-vmax")
    soft = run(Scenario(road=SHORT), "mr-0v")
    assert np.all(hard.voltages == 2.0) and np.all(soft.voltages == 0.0)
    assert hard.metrics["rms_susp_defl"] < soft.metrics["rms_susp_defl"]


def test_same_seed_same_run_and_noise_changes_it():
    sc = Scenario(road=SHORT, sensors=SensorModel(accel_noise_rms=0.05, accel_lsb=0.01, seed=7))
    a, b = run(sc, "semi-active"), run(sc, "semi-active")
    np.testing.assert_array_equal(a.voltages, b.voltages)
    c = run(Scenario(road=SHORT, sensors=SensorModel(accel_noise_rms=0.05, accel_lsb=0.01, seed=8)),
            "semi-active")
    assert not np.array_equal(a.voltages, c.voltages)


def test_transport_sits_between_plant_and_ecu():
    class Halve:
        def sensor(self, s):
            return s

        def command(self, v):
            return 0.5 * v

    r = run(Scenario(road=SHORT), "semi-active", transport=Halve())
    free = run(Scenario(road=SHORT), "semi-active")
    assert np.max(r.voltages) <= 1.0 and not np.array_equal(r.voltages, free.voltages)


def test_plant_side_refuses_past_the_end():
    p = PlantSide(Scenario(road=FlatRoad(0.005)))
    for _ in range(p.n_ticks):
        p.apply(0.0)
    with pytest.raises(IndexError):
        p.apply(0.0)


def test_unknown_mode_is_a_clear_error():
    with pytest.raises(ValueError, match="unknown mode 'semi'"):
        PlantSide(Scenario(road=SHORT), "semi")
