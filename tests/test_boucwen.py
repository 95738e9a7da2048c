"""Bouc-Wen reference: fixed-step RK4 against the implicit solver at the
stated step, voltage dependence, hysteresis direction, dissipation, preload."""
import numpy as np
import pytest

from sim.boucwen import BoucWenDamper, BoucWenParams, prescribed_response, step_error
from sim.fv_loops import PAPER_VOLTAGES, Stroke, boucwen_loop


def test_rk4_matches_implicit_reference_at_the_stated_step():
    # 15 mm at 10 Hz (0.94 m/s) with h*max|xd| = 9.4e-6 m, within the stated
    # 1e-5 m; 1.2 cycles, so the reversals and the stiff yield are covered.
    stroke = Stroke(freq=10.0)
    h, t_end = 1e-5, 0.12
    assert np.all(step_error(stroke, h, t_end) < 1e-3)
    # The step matters: five times coarser is visibly wrong (about 0.3 of peak).
    assert step_error(stroke, 5 * h, t_end, voltages=(7.0,))[0] > 0.05


def test_reference_does_not_depend_on_the_implicit_method():
    stroke = Stroke()
    t = np.linspace(0.0, 1.0, 501)
    lsoda = prescribed_response(stroke, t, 3.0, method="LSODA")
    radau = prescribed_response(stroke, t, 3.0, method="Radau")
    assert np.abs(lsoda - radau).max() < 1e-5 * np.abs(radau).max()


@pytest.fixture(scope="module")
def loops():
    return [boucwen_loop(v) for v in PAPER_VOLTAGES]


def test_force_and_dissipated_energy_grow_with_voltage(loops):
    peaks = [np.abs(l.force).max() for l in loops]
    # Energy per cycle: the loop area in the F-x plane, positive for a damper.
    energy = [np.trapezoid(l.force, l.x) / 5 for l in loops]  # five recorded cycles
    assert np.all(np.diff(peaks) > 0.0), peaks
    assert energy[0] > 0.0 and np.all(np.diff(energy) > 0.0), energy
    # Scale check at 1 V, 15 mm, 2 Hz: about 0.9 kN (Spencer's alpha*z and c0*xd).
    assert 700.0 < peaks[0] < 1200.0


def test_force_lags_velocity_hysteresis(loops):
    for l in loops:
        accel = (l.xdd > 0) & (np.abs(l.xd - 0.1) < 0.003)   # |xd| rising through 0.1 m/s
        decel = (l.xdd < 0) & (np.abs(l.xd - 0.1) < 0.003)   # falling through 0.1 m/s
        gap = l.force[decel].mean() - l.force[accel].mean()
        assert gap > 0.01 * np.abs(l.force).max(), (l.voltage, gap)
        # At zero velocity the force still opposes the motion just ended.
        top, bottom = np.argmax(l.x), np.argmin(l.x)
        assert l.force[top] > 0.0 > l.force[bottom]


def test_preload_is_the_constant_accumulator_force():
    p = BoucWenParams()
    stroke = Stroke()
    t = np.linspace(0.0, 0.5, 101)
    diff = prescribed_response(stroke, t, 2.0, preload=True) - prescribed_response(stroke, t, 2.0)
    assert np.allclose(diff, -p.k1 * p.x0, atol=1e-6)


def test_plant_protocol_shapes_and_rest_state():
    d = BoucWenDamper()
    s = d.initial_state()
    assert d.n_states == 3 and s.shape == (3,)
    f, ds = d.force(0.0, 0.0, 0.0, 2.0, s)
    assert f == 0.0 and len(ds) == 3
    assert ds[2] == pytest.approx(d.params.eta * 2.0)   # coil current rises towards 2 V
