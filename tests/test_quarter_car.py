"""The quarter-car plant: modes, rest, RK4 order, force signs and energy, the
firmware damper in the loop, input checks."""
import math

import numpy as np
import pytest

from bindings import firmware as fw
from sim.dampers import AlgebraicDamper, LinearDamper, NoDamper
from sim.quarter_car import QuarterCar, QuarterCarParams

P = QuarterCarParams()


def modal_poles(m2, m1, k2, c2, k1):
    """Eigenvalues (upper half plane) of M q'' + C q' + K q = 0, q = [z2, z1],
    written out here independently of the plant."""
    M = np.diag([m2, m1])
    C = np.array([[c2, -c2], [-c2, c2]])
    K = np.array([[k2, -k2], [-k2, k2 + k1]])
    Mi = np.linalg.inv(M)
    A = np.block([[np.zeros((2, 2)), np.eye(2)], [-Mi @ K, -Mi @ C]])
    lam = np.linalg.eigvals(A)
    lam = lam[lam.imag > 0]
    return lam[np.argsort(np.abs(lam))]


def prony_poles(signals, dt, order=4):
    """Continuous poles of a sum of `order` damped exponentials, by linear
    prediction (least squares over all signals) on the sampled response."""
    rows, rhs = [], []
    for y in signals:
        for k in range(order, len(y)):
            rows.append(y[k - order:k][::-1])
            rhs.append(y[k])
    a = np.linalg.lstsq(np.array(rows), np.array(rhs), rcond=None)[0]
    lam = np.log(np.roots(np.r_[1.0, -a]).astype(complex)) / dt
    lam = lam[lam.imag > 0]
    return lam[np.argsort(np.abs(lam))]


def free_vibration(params, n_ticks, substeps=4, z2_0=0.01):
    car = QuarterCar(params, NoDamper(), substeps=substeps)
    car.set_state(z2_0, 0.0, 0.0, 0.0)
    rows = [car.step(0.0, 0.0) for _ in range(n_ticks)]
    return np.array([r.z2 for r in rows]), np.array([r.z1 for r in rows])


def test_free_vibration_matches_analytic_modes():
    p = QuarterCarParams(friction=False)
    want = modal_poles(p.m2, p.m1, p.k2, p.c2, p.k1)
    np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(p.state_matrix())),
                               np.sort_complex(np.r_[want, want.conj()]), rtol=1e-12)
    z2, z1 = free_vibration(p, 3000)
    dec = 5  # 5 ms samples: the 12 Hz wheel mode stays well below Nyquist
    got = prony_poles([z2[::dec], z1[::dec]], 1e-3 * dec)
    # |poles|/2pi: body ~1.26 Hz, wheel ~11.9 Hz (damped 1.20 and 11.3 Hz); a 1% error in a mass or stiffness moves
    # a natural frequency by ~0.5%, 5000x the tolerance.
    np.testing.assert_allclose(np.abs(got), np.abs(want), rtol=1e-6)
    np.testing.assert_allclose(-got.real / np.abs(got), -want.real / np.abs(want), atol=1e-6)


@pytest.mark.parametrize("wrong", [{"m2": 242.4}, {"k1": 161600.0}])
def test_modal_check_detects_a_one_percent_parameter_error(wrong):
    """The same estimate on a car with one parameter 1% off misses the paper's modes."""
    p = QuarterCarParams(friction=False)
    want = modal_poles(p.m2, p.m1, p.k2, p.c2, p.k1)
    z2, z1 = free_vibration(QuarterCarParams(friction=False, **wrong), 3000)
    got = prony_poles([z2[::5], z1[::5]], 5e-3)
    assert np.max(np.abs(np.abs(got) / np.abs(want) - 1.0)) > 1e-3


@pytest.mark.parametrize("friction", [False, True])
@pytest.mark.parametrize("damper", [NoDamper(), LinearDamper(1000.0), AlgebraicDamper()],
                         ids=["none", "linear", "algebraic"])
@pytest.mark.parametrize("layout", ["parallel", "replace"])
def test_rest_without_road_or_control_is_exact(friction, damper, layout):
    car = QuarterCar(QuarterCarParams(friction=friction, layout=layout), damper, substeps=4)
    car.reset()
    for _ in range(2000):
        out = car.step(0.0, 0.0, voltage=0.0)
    # The damper's rest force (f0 preload, ~1.1 N at 0 V) is in the static
    # equilibrium: every force balances exactly, so nothing moves at all.
    assert car.state == (0.0, 0.0, 0.0, 0.0)
    assert out.z2dd == 0.0 and out.z1dd == 0.0 and out.tyre_load == 0.0


def test_rest_force_is_the_firmware_preload():
    car = QuarterCar(P, AlgebraicDamper(), substeps=4)
    assert car.fd_rest == float(fw.Damper().force(0.0, 0.0, 0.0))
    assert 1.0 < car.fd_rest < 1.5  # f0(0) = 1.51/(1 + 0.34) of the RD-1005 reading


def _sine_road(n_ticks, dt, amp=0.02, f=3.0):
    return amp * np.sin(2 * np.pi * f * np.arange(n_ticks + 1) * dt)


class MaxwellDamper:
    """Test damper with one state: spring ks in series with dashpot c (y is
    the dashpot's displacement). Linear, so RK4 must show 4th order on the
    joint state only if the plant integrates y with the body and the wheel."""

    n_states = 1

    def __init__(self, ks=50000.0, c=1000.0):
        self.ks, self.c = ks, c

    def initial_state(self):
        return np.zeros(1)

    def force(self, x, xd, xdd, v, zs):
        f = self.ks * (x - zs[0])
        return f, (f / self.c,)


@pytest.mark.parametrize("damper", [LinearDamper(1000.0), MaxwellDamper()], ids=["linear", "maxwell"])
def test_rk4_error_falls_16x_per_halved_substep(damper):
    dt, n_ticks = 5e-3, 200  # a coarse tick, so that the error is far above round-off
    q = _sine_road(n_ticks, dt)
    params = QuarterCarParams(friction=False)

    def final(substeps):
        car = QuarterCar(params, damper, substeps=substeps, dt=dt)
        return np.array(car.run(q)["z1"])

    ref = final(64)
    errs = [np.max(np.abs(final(s) - ref)) for s in (2, 4, 8)]
    ratios = [errs[0] / errs[1], errs[1] / errs[2]]
    for r in ratios:
        assert 12.0 < r < 20.0, (errs, ratios)


def test_ideal_force_acts_minus_on_body_plus_on_wheel():
    car = QuarterCar(QuarterCarParams(friction=False), NoDamper(), substeps=4)
    car.reset()
    now = car.output(force=100.0)  # at rest only the force acts
    assert now.fd == 100.0
    assert now.z2dd * P.m2 == pytest.approx(-100.0, rel=1e-12)
    assert now.z1dd * P.m1 == pytest.approx(100.0, rel=1e-12)
    out = car.step(0.0, 0.0, force=100.0)  # extension force: body pushed down, wheel up
    assert out.z2 < 0.0 < out.z1 and out.x < 0.0


@pytest.mark.parametrize("friction", [False, True])
def test_outputs_satisfy_the_equations_of_motion(friction):
    p = QuarterCarParams(friction=friction)
    car = QuarterCar(p, AlgebraicDamper(), substeps=4)
    q = _sine_road(500, 1e-3)
    r = car.run(q, voltage=1.0)
    ff = p.Fr * np.tanh(r["xd"] / p.v_eps) if friction else 0.0
    fs = p.k2 * r["x"] + p.c2 * r["xd"] + ff + (r["fd"] - car.fd_rest)
    np.testing.assert_allclose(p.m2 * r["z2dd"], -fs, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(p.m1 * r["z1dd"], fs - p.k1 * (r["z1"] - q), rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(r["tyre_load"], p.k1 * r["tyre_defl"])
    assert np.all(r["static_load"] == pytest.approx((p.m1 + p.m2) * p.g))


def test_algebraic_damper_is_the_firmware_function():
    rng = np.random.default_rng(3)
    xd, xdd, v = rng.uniform(-1, 1, 200), rng.normal(0, 2, 200), rng.uniform(0, 12, 200)
    for overrides in ({}, {"model": 1}, {"fy.a": 900.0, "xd0": 0.05}):
        d = AlgebraicDamper(**overrides)
        # Only the sign of xdd: |xdd| < 1 m/s^2 must not weigh the branch less.
        want = fw.Damper(**overrides).force(xd, np.sign(xdd), v)
        got = [d.force(0.0, a, b, c, ())[0] for a, b, c in zip(xd, xdd, v)]
        assert d.force(0.0, 0.1, 1.0, 1.0, ())[1] == ()
        np.testing.assert_array_equal(np.float32(got), want)  # the same C function, bit for bit
    smooth = AlgebraicDamper(xdd_eps=2.0)
    got = [smooth.force(0.0, a, b, c, ())[0] for a, b, c in zip(xd, xdd, v)]
    np.testing.assert_array_equal(np.float32(got), fw.Damper().force(xd, np.tanh(xdd / 2.0), v))
    with pytest.raises(fw.ParameterError, match="cb"):
        AlgebraicDamper(cb=-1.0)
    with pytest.raises(ValueError, match="xdd_eps"):
        AlgebraicDamper(xdd_eps=-1.0)


def energy(p, r):
    return (0.5 * p.m2 * r["z2d"] ** 2 + 0.5 * p.m1 * r["z1d"] ** 2
            + 0.5 * p.k2 * r["x"] ** 2 + 0.5 * p.k1 * r["tyre_defl"] ** 2)


def decay(damper, voltage, n_ticks=3000):
    p = QuarterCarParams(friction=False, layout="replace")  # the MR damper is the only damper
    car = QuarterCar(p, damper, substeps=8)
    car.set_state(0.03, 0.0, 0.0, 0.0)
    r = car.run(np.zeros(n_ticks + 1), voltage=voltage, reset=False)
    return p, car, r


def test_linear_damper_only_dissipates():
    p, _, r = decay(LinearDamper(1500.0), 0.0)
    e = energy(p, r)
    assert np.all(np.diff(e) <= 1e-12 * e[0])
    assert e[-1] < 0.05 * e[0]


@pytest.mark.parametrize("voltage", [0.0, 1.0, 2.0])
def test_mr_damper_energy_balance(voltage):
    """E(0) - E(t) equals the work of the damper force on the stroke: the
    sign of fd on body and wheel is right and the loop dissipates net energy
    (the eq. (1) loop can briefly deliver power where sgn(xdd) leads xd)."""
    p, car, r = decay(AlgebraicDamper(), voltage)
    e = energy(p, r)
    # Work of the damper's dynamic force (its rest force does no net work: x
    # starts and ends near 0), trapezoidal at the 1 ms ticks.
    power = (r["fd"] - car.fd_rest) * r["xd"]
    work = np.concatenate([[0.0], np.cumsum(0.5 * (power[1:] + power[:-1])) * 1e-3])
    assert e[-1] < 0.1 * e[0]
    np.testing.assert_allclose(e[0] - e, work, atol=0.005 * e[0])


def test_friction_dissipates_and_holds_within_the_breakaway_band():
    p = QuarterCarParams(friction=True, layout="replace")
    car = QuarterCar(p, NoDamper(), substeps=4)
    car.set_state(0.05, 0.0, 0.0, 0.0)
    r = car.run(np.zeros(4001), reset=False)
    e = energy(p, r)
    assert e[-1] < 0.01 * e[0]
    # Coulomb friction stops the body where the spring force k2*x is within
    # about Fr (smoothing lets it creep slowly further in).
    assert abs(r["x"][-1]) < 1.05 * p.Fr / p.k2


def test_bad_inputs_are_refused_clearly():
    with pytest.raises(ValueError, match="m2"):
        QuarterCarParams(m2=0.0)
    with pytest.raises(ValueError, match="layout"):
        QuarterCarParams(layout="series")
    with pytest.raises(ValueError, match="substeps"):
        QuarterCar(P, substeps=0)
    with pytest.raises(ValueError, match="v_eps"):
        QuarterCar(QuarterCarParams(v_eps=1e-4), substeps=1)
    car = QuarterCar(P, AlgebraicDamper())
    with pytest.raises(ValueError, match="not both"):
        car.step(0.0, 0.0, voltage=1.0, force=10.0)
    with pytest.raises(ValueError, match="len"):
        car.run(np.zeros(11), voltage=np.zeros(5))
    with pytest.raises(ValueError, match="protocol"):
        QuarterCar(P, damper=object())


def test_run_equals_stepping_tick_by_tick():
    q = _sine_road(300, 1e-3)
    volts = np.linspace(0.0, 2.0, 300)
    car = QuarterCar(P, AlgebraicDamper(), substeps=4)
    r = car.run(q, voltage=volts)
    car.reset(q[0])
    outs = [car.step(q[i], q[i + 1], voltage=volts[i]) for i in range(300)]
    np.testing.assert_array_equal(r["z2dd"][1:], [o.z2dd for o in outs])
    assert r["t"][-1] == pytest.approx(0.3)
    assert math.isclose(car.t, 0.3)


@pytest.mark.parametrize("f", [1.2, 4.0, 11.0])
def test_road_to_body_transmissibility(f):
    """Steady-state body acceleration on a sine road equals |s^2 * Z2/Q| of the
    linear car, with Z2/Q from the equations of motion written out here."""
    p = QuarterCarParams(friction=False)
    s = 2j * np.pi * f
    m2, m1, k2, c2, k1 = p.m2, p.m1, p.k2, p.c2, p.k1
    # [m2 s^2 + c2 s + k2, -(c2 s + k2); -(c2 s + k2), m1 s^2 + c2 s + k2 + k1] [Z2; Z1] = [0; k1 Q]
    det = (m2 * s**2 + c2 * s + k2) * (m1 * s**2 + c2 * s + k2 + k1) - (c2 * s + k2) ** 2
    want = abs(s**2 * (c2 * s + k2) * k1 / det)
    n = 8000
    q = _sine_road(n, 1e-3, amp=0.01, f=f)
    r = QuarterCar(p, NoDamper(), substeps=4).run(q)
    tail = r["z2dd"][-int(round(4.0 * f)) * int(round(1000 / f)):]  # whole cycles after 4 s
    got = np.sqrt(2.0) * np.sqrt(np.mean(tail ** 2)) / 0.01
    assert got == pytest.approx(want, rel=5e-3)


def test_bouc_wen_drops_in_with_joint_states():
    """The three-state Bouc-Wen model runs in the plant; its coil state u
    follows the held voltage with the first-order lag eta."""
    from sim.boucwen import BoucWenDamper

    bw = BoucWenDamper()
    car = QuarterCar(QuarterCarParams(friction=False), bw, substeps=100)  # 10 us substeps
    car.reset()
    for _ in range(10):
        out = car.step(0.0, 0.0, voltage=1.0)
    assert car.state[-1] == pytest.approx(1.0 - math.exp(-bw.params.eta * 0.01), rel=1e-6)
    assert out.fd == pytest.approx(0.0, abs=1e-9)  # no motion, no Bouc-Wen force
