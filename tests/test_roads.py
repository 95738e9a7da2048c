"""Road inputs: ISO 8608 spectrum of the random road, bump and sweep shapes."""
import math

import numpy as np
import pytest
from scipy.signal import welch

from sim.roads import GQ_N0, BumpRoad, RandomRoad, SineSweep, iso8608_psd, road_from_dict

DT = 1e-3
OCTAVES = [0.05, 0.1, 0.2, 0.4, 0.8, 1.6, 3.2, 5.0]  # cycles/m; the last band is cut at 5


def band_errors(road, dt=DT, nperseg=8192):
    """Welch PSD of the road in space, relative to Gq(n), per octave band."""
    _, q = road.generate(dt)
    f, g = welch(q, fs=1.0 / dt, nperseg=nperseg)
    n, gn = f / road.speed, g * road.speed  # time -> space: n = f/v, G(n) = v*G(f)
    errs = []
    for lo, hi in zip(OCTAVES[:-1], OCTAVES[1:]):
        m = (n >= lo) & (n < hi)
        assert m.sum() >= 3, (lo, hi)
        errs.append(gn[m].mean() / iso8608_psd(n[m], road.road_class).mean() - 1.0)
    return np.array(errs)


@pytest.mark.parametrize("speed", [20.0, 10.0])
def test_class_c_psd_matches_iso8608_in_octave_bands(speed):
    # 200 s: ~50 Welch segments of 8.2 s; the band errors measured are < 10%.
    errs = band_errors(RandomRoad("C", speed=speed, duration=200.0, seed=1))
    assert np.all(np.abs(errs) < 0.25), errs


def test_psd_does_not_depend_on_the_time_step():
    """Exact discretisation: a 5 ms road has the same spectrum as a 1 ms one."""
    errs = band_errors(RandomRoad("C", speed=20.0, duration=400.0, seed=2), dt=5e-3, nperseg=2048)
    # Bands up to 1.6 cycles/m (32 Hz); above, the sampled 1/f^2 spectrum
    # folds back from the 100 Hz Nyquist frequency (+18% at 32-64 Hz), as any
    # sampling of the continuous road does.
    assert np.all(np.abs(errs[:5]) < 0.1), errs


def test_classes_scale_by_four():
    assert [GQ_N0[c] / GQ_N0["A"] for c in "ABCDEFGH"] == [4.0 ** i for i in range(8)]
    assert GQ_N0["C"] == pytest.approx(256e-6)
    _, qc = RandomRoad("C", seed=5).generate(DT)
    _, qd = RandomRoad("D", seed=5).generate(DT)
    np.testing.assert_allclose(qd, 2.0 * qc)  # same noise, PSD x4: amplitude x2


def test_stationary_rms_matches_the_filter():
    road = RandomRoad("C", speed=20.0, duration=300.0, seed=3)
    _, q = road.generate(DT)
    # Variance pi*n0^2*Gq(n0)/(2*n00) of the first-order filter: 19 mm for class C.
    assert road.rms == pytest.approx(math.sqrt(math.pi * 0.1 ** 2 * 256e-6 / (2 * 0.011)))
    assert np.std(q) == pytest.approx(road.rms, rel=0.1)


def test_seeded_and_reproducible():
    a = RandomRoad("C", seed=7).generate(DT)[1]
    np.testing.assert_array_equal(a, RandomRoad("C", seed=7).generate(DT)[1])
    assert not np.allclose(a, RandomRoad("C", seed=8).generate(DT)[1])
    assert RandomRoad("C", seed=7, start="zero").generate(DT)[1][0] == 0.0


def test_bump_shape():
    b = BumpRoad(height=0.05, length=2.0, speed=10.0, t_start=0.5, duration=2.0)
    t, q = b.generate(DT)
    assert t[-1] == pytest.approx(2.0) and t.size == 2001
    on = t[q > 0]
    assert on[0] == pytest.approx(0.5, abs=1.5 * DT)
    assert on[-1] == pytest.approx(0.5 + 2.0 / 10.0, abs=1.5 * DT)  # length/speed on the bump
    assert q.max() == pytest.approx(0.05)
    assert t[np.argmax(q)] == pytest.approx(0.6, abs=DT)
    assert np.all(q[t < 0.5] == 0) and np.all(q[t > 0.71] == 0)


@pytest.mark.parametrize("spacing", ["log", "linear"])
def test_sweep_frequency_by_zero_crossings(spacing):
    s = SineSweep(amplitude=0.01, f_start=1.0, f_end=16.0, duration=10.0, spacing=spacing)
    t, q = s.generate(DT)
    assert np.max(np.abs(q)) == pytest.approx(0.01, rel=1e-3)
    # Count zero crossings in each second: about 2*f at the window's middle.
    for k in (1, 4, 8):
        w = q[(t >= k) & (t < k + 1)]
        crossings = np.count_nonzero(np.diff(np.signbit(w)))
        f_mid = s.frequency(k + 0.5)
        assert abs(crossings - 2.0 * f_mid) <= 0.1 * 2.0 * f_mid + 1, (k, crossings, f_mid)
    if spacing == "log":
        assert s.frequency(5.0) == pytest.approx(4.0)  # geometric middle of 1..16 Hz
    else:
        assert s.frequency(5.0) == pytest.approx(8.5)


@pytest.mark.parametrize("road", [RandomRoad("B", speed=15.0, seed=4), BumpRoad(), SineSweep()])
def test_description_round_trip(road):
    d = road.to_dict()
    assert road_from_dict(d) == road
    np.testing.assert_array_equal(road_from_dict(d).generate(DT)[1], road.generate(DT)[1])


def test_bad_roads_are_refused():
    with pytest.raises(ValueError, match="class"):
        RandomRoad("Z")
    with pytest.raises(ValueError, match="speed"):
        RandomRoad("C", speed=-1.0)
    with pytest.raises(ValueError, match="spacing"):
        SineSweep(spacing="cubic")
    with pytest.raises(ValueError, match="t_start"):
        BumpRoad(t_start=5.0, duration=3.0)
    with pytest.raises(ValueError, match="dt"):
        BumpRoad().generate(0.0)
    with pytest.raises(ValueError, match="kind"):
        road_from_dict({"kind": "cobbles"})
