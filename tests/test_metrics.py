"""Ride metrics on signals whose answers are known in closed form."""
import numpy as np
import pytest

from sim import iso2631
from sim.metrics import METRIC_KEYS, body_accel_psd, ride_metrics

DT = 1e-3
STATIC = 2648.7


def synthetic(duration=20.0, a_acc=2.0, f_acc=5.0, a_x=0.01, a_tyre=500.0):
    t = np.arange(int(duration / DT) + 1) * DT
    return {
        "t": t,
        "z2dd": a_acc * np.sin(2 * np.pi * f_acc * t),
        "x": a_x * np.cos(2 * np.pi * 1.5 * t),
        "tyre_load": a_tyre * np.sin(2 * np.pi * 10.0 * t),
        "static_load": np.full(t.size, STATIC),
    }


def test_metrics_of_sines():
    m = ride_metrics(synthetic(), DT, discard=5.0)
    assert set(m) == set(METRIC_KEYS)
    r2 = np.sqrt(2.0)
    assert m["rms_body_accel"] == pytest.approx(2.0 / r2, rel=1e-3)
    assert m["rms_body_accel_wk"] == pytest.approx(iso2631.magnitude(5.0) * 2.0 / r2, rel=3e-3)
    assert m["rms_susp_defl"] == pytest.approx(0.01 / r2, rel=1e-3)
    assert m["peak_susp_defl"] == pytest.approx(0.01, rel=1e-4)
    assert m["rms_tyre_load"] == pytest.approx(500.0 / r2, rel=1e-3)
    assert m["rms_tyre_load_ratio"] == pytest.approx(500.0 / r2 / STATIC, rel=1e-3)
    assert m["tyre_liftoff_fraction"] == 0.0


def test_discard_drops_the_transient():
    run = synthetic()
    run["x"][: int(2.0 / DT)] = 0.2  # a 0.2 m start-up transient
    assert ride_metrics(run, DT)["peak_susp_defl"] == pytest.approx(0.2)
    assert ride_metrics(run, DT, discard=2.5)["peak_susp_defl"] == pytest.approx(0.01, rel=1e-4)


def test_liftoff_fraction():
    run = synthetic(a_tyre=2.0 * STATIC)  # sin > 0.5 for 1/3 of the time
    assert ride_metrics(run, DT, discard=1.0)["tyre_liftoff_fraction"] == pytest.approx(1 / 3, abs=0.01)


def test_psd_peak_and_parseval():
    run = synthetic(duration=40.0)
    f, p = body_accel_psd(run, DT, discard=1.0)
    assert f[np.argmax(p)] == pytest.approx(5.0, abs=f[1])
    var = np.trapezoid(p, f)
    assert var == pytest.approx(np.var(run["z2dd"][1000:]), rel=0.02)


def test_bad_runs_are_refused():
    with pytest.raises(ValueError, match="tyre_load"):
        ride_metrics({"z2dd": np.zeros(10), "x": np.zeros(10), "static_load": 1.0}, DT)
    with pytest.raises(ValueError, match="discard"):
        ride_metrics(synthetic(duration=1.0), DT, discard=5.0)
    run = synthetic()
    run["x"] = run["x"][:-1]
    with pytest.raises(ValueError, match="shape"):
        ride_metrics(run, DT)
