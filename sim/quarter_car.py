"""The 2-DOF quarter car of the paper, eqs. (5)-(8), stepped one controller tick at a time.

    m2*z2dd = -k2*x - c2*xd - Ff - (fd - fd_rest)
    m1*z1dd =  k2*x + c2*xd + Ff + (fd - fd_rest) - k1*(z1 - q)

z2 body, z1 wheel, q road (up positive, from static equilibrium), stroke
x = z2 - z1 (extension positive), fd damper force (extension positive: -fd on
the body, +fd on the wheel). Ff = Fr*tanh(xd/v_eps) is the smoothed Coulomb
friction (switchable). Layout 'parallel' keeps c2 next to the MR damper (the
paper's equations); 'replace' drops c2 (the MR damper is the car's only damper).

fd_rest is the damper's force at rest (x = xd = 0, V = 0, initial states): a
static force such as the accumulator preload f0 of eq. (1) (about 1.1 N for the
RD-1005 reading) is carried in the static equilibrium like gravity, so the car
at rest stays at x = 0. The reported fd is the damper's full force.

Integration: fixed-step classical RK4, `substeps` steps per controller tick,
with the damper's internal states integrated jointly with z2, z2d, z1, z1d.
The road is linear in time within the tick (q0 at its start, q1 at its end);
the coil voltage or the ideal force is held over the tick. Scalars are plain
Python floats: at this size numpy's per-call overhead would dominate.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import NamedTuple

import numpy as np

from sim.dampers import DamperModel, NoDamper

LAYOUTS = ("parallel", "replace")

# Real-axis stability limit of classical RK4 is |lambda*h| < 2.785; keep a margin.
_RK4_LAMBDA_H_MAX = 2.0


@dataclass(frozen=True)
class QuarterCarParams:
    """Vehicle (plant) parameters of one corner; defaults are the paper's."""

    m2: float = 240.0
    """Sprung (body) mass of the corner, kg."""
    m1: float = 30.0
    """Unsprung (wheel, hub, brake) mass, kg."""
    k2: float = 16000.0
    """Suspension spring stiffness, N/m."""
    c2: float = 1400.0
    """Passive suspension damping, N s/m (used only with layout 'parallel')."""
    k1: float = 160000.0
    """Tyre vertical stiffness, N/m (a linear spring that also pulls: no lift-off)."""
    Fr: float = 300.0
    """Suspension friction amplitude, N: Ff = Fr*tanh(xd/v_eps) when friction is on."""
    g: float = 9.81
    """Gravity, m/s^2: sets only the static tyre load (m1 + m2)*g."""
    friction: bool = True
    """Coulomb friction on (the paper's Fr term, read as dynamic friction) or off."""
    v_eps: float = 0.01
    """Friction smoothing velocity, m/s. tanh reaches 76% of Fr at 10 mm/s and
    96% at 20 mm/s, against stroke rates of ~0.1-0.5 m/s on a class C road at
    20 m/s, so friction is close to ideal Coulomb where it matters. Smaller
    v_eps makes friction a viscous term of slope Fr/v_eps (30 kN s/m here),
    whose eigenvalue Fr/(v_eps*mu), mu = m1*m2/(m1+m2), bounds the RK4 substep
    (1.1e3 1/s here: h <= 1.8 ms); the plant refuses unstable substeps."""
    layout: str = "parallel"
    """'parallel': MR damper in parallel with c2 (paper); 'replace': instead of c2."""

    def __post_init__(self):
        for name in ("m2", "m1", "k2", "k1", "g", "v_eps"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ValueError(f"QuarterCarParams.{name} must be a finite number > 0, got {value!r}")
        for name in ("c2", "Fr"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
                raise ValueError(f"QuarterCarParams.{name} must be a finite number >= 0, got {value!r}")
        if self.layout not in LAYOUTS:
            raise ValueError(f"QuarterCarParams.layout must be one of {LAYOUTS}, got {self.layout!r}")
        if not isinstance(self.friction, bool):
            raise ValueError(f"QuarterCarParams.friction must be True or False, got {self.friction!r}")

    @property
    def static_load(self) -> float:
        """Static tyre load (m1 + m2)*g, N."""
        return (self.m1 + self.m2) * self.g

    @property
    def c2_effective(self) -> float:
        """The passive damping the equations use: c2, or 0 with layout 'replace'."""
        return self.c2 if self.layout == "parallel" else 0.0

    def state_matrix(self) -> np.ndarray:
        """A of d/dt [z2, z2d, z1, z1d] = A @ state for the linear car (fd = 0,
        no friction, q = 0): its eigenvalues give the body and wheel modes."""
        m2, m1, k2, k1, c = self.m2, self.m1, self.k2, self.k1, self.c2_effective
        return np.array([
            [0.0, 1.0, 0.0, 0.0],
            [-k2 / m2, -c / m2, k2 / m2, c / m2],
            [0.0, 0.0, 0.0, 1.0],
            [k2 / m1, c / m1, -(k1 + k2) / m1, -c / m1],
        ])

    def to_dict(self) -> dict:
        return asdict(self)


class StepOutput(NamedTuple):
    """The plant after a tick: states, accelerations (what an IMU sees), stroke, loads."""

    t: float            # time at the end of the tick, s
    z2: float           # body displacement, m
    z2d: float          # body velocity, m/s
    z1: float           # wheel displacement, m
    z1d: float          # wheel velocity, m/s
    z2dd: float         # body acceleration, m/s^2
    z1dd: float         # wheel acceleration, m/s^2
    x: float            # stroke z2 - z1, m (extension +)
    xd: float           # stroke rate, m/s
    fd: float           # damper force (full, incl. its static part), N (extension +)
    tyre_defl: float    # z1 - q, m
    tyre_load: float    # dynamic tyre load k1*(z1 - q), N (positive: tyre less loaded)
    static_load: float  # (m1 + m2)*g, N


class QuarterCar:
    """The quarter car with a damper model, stepped one controller tick at a time.

        plant = QuarterCar(QuarterCarParams(), AlgebraicDamper(), substeps=4)
        out = plant.reset()                    # at rest on road height q0
        out = plant.step(q0, q1, voltage=v)    # semi-active: damper at coil voltage v
        out = plant.step(q0, q1, force=fc)     # active: ideal force fd = fc

    With `force` the damper model is bypassed (its states are held) and fd is
    the given force, so the active car is `QuarterCar(damper=NoDamper())` driven
    by force. `run()` steps a whole road for open-loop runs.
    """

    def __init__(self, params: QuarterCarParams | None = None, damper: DamperModel | None = None,
                 substeps: int = 4, dt: float = 1e-3):
        self.params = params if params is not None else QuarterCarParams()
        self.damper = damper if damper is not None else NoDamper()
        if isinstance(substeps, bool) or not isinstance(substeps, int) or substeps < 1:
            raise ValueError(f"substeps must be an integer >= 1, got {substeps!r}")
        if not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0):
            raise ValueError(f"dt must be a finite number > 0 s, got {dt!r}")
        for attr in ("n_states", "initial_state", "force"):
            if not hasattr(self.damper, attr):
                raise ValueError(f"damper {type(self.damper).__name__} lacks '{attr}' "
                                 "of the sim.dampers.DamperModel protocol")
        self.substeps = substeps
        self.dt = float(dt)
        self.h = self.dt / substeps
        p = self.params
        if p.friction:
            mu = p.m1 * p.m2 / (p.m1 + p.m2)
            lam = p.Fr / (p.v_eps * mu)
            if lam * self.h > _RK4_LAMBDA_H_MAX:
                raise ValueError(
                    f"friction smoothing v_eps={p.v_eps} m/s is too stiff for the substep "
                    f"{self.h:g} s (Fr/(v_eps*mu)*h = {lam * self.h:.2f} > {_RK4_LAMBDA_H_MAX}): "
                    f"use more substeps or a larger v_eps")
        # Plain-float copies of the coefficients used in the inner loop.
        self._m2i = 1.0 / p.m2
        self._m1i = 1.0 / p.m1
        self._k2, self._k1 = float(p.k2), float(p.k1)
        self._c2 = float(p.c2_effective)
        self._fr = float(p.Fr) if p.friction else 0.0
        self._vepsi = 1.0 / p.v_eps
        self._static_load = p.static_load
        self._nz = int(self.damper.n_states)
        zs0 = np.asarray(self.damper.initial_state(), dtype=float)
        if zs0.shape != (self._nz,):
            raise ValueError(f"damper initial_state() has shape {zs0.shape}, "
                             f"expected ({self._nz},) from its n_states")
        self._zs0 = tuple(float(z) for z in zs0)
        self._zero_dzs = (0.0,) * self._nz
        self.fd_rest = float(self.damper.force(0.0, 0.0, 0.0, 0.0, self._zs0)[0])
        self.reset()

    # ---- state ----
    def reset(self, q0: float = 0.0) -> StepOutput:
        """Put the car at rest on road height q0 at t = 0; returns that output."""
        q0 = float(q0)
        return self.set_state(q0, 0.0, q0, 0.0, q=q0)

    def set_state(self, z2: float, z2d: float, z1: float, z1d: float,
                  zs=None, q: float = 0.0, t: float = 0.0) -> StepOutput:
        """Set the states explicitly (e.g. an initial displacement); zs defaults to rest."""
        self._z2, self._z2d, self._z1, self._z1d = float(z2), float(z2d), float(z1), float(z1d)
        if zs is None:
            self._zs = self._zs0
        else:
            zs = tuple(float(z) for z in zs)
            if len(zs) != self._nz:
                raise ValueError(f"zs has {len(zs)} states, the damper has {self._nz}")
            self._zs = zs
        self._xdd = 0.0
        self.t = float(t)
        self._q = float(q)
        return self.output(voltage=0.0)

    @property
    def state(self) -> tuple:
        """(z2, z2d, z1, z1d, *zs) now."""
        return (self._z2, self._z2d, self._z1, self._z1d) + self._zs

    @property
    def static_load(self) -> float:
        return self._static_load

    # ---- dynamics ----
    def _deriv(self, z2, z2d, z1, z1d, zs, q, v, force):
        """Accelerations, damper force and damper state rates at one state."""
        x = z2 - z1
        xd = z2d - z1d
        if force is None:
            fd, dzs = self.damper.force(x, xd, self._xdd, v, zs)
        else:
            fd, dzs = force, self._zero_dzs
        fs = self._k2 * x + self._c2 * xd + self._fr * math.tanh(xd * self._vepsi) + (fd - self.fd_rest)
        z2dd = -fs * self._m2i
        z1dd = (fs - self._k1 * (z1 - q)) * self._m1i
        self._xdd = z2dd - z1dd
        return z2dd, z1dd, fd, dzs

    def output(self, voltage: float = 0.0, force: float | None = None) -> StepOutput:
        """The sensor-like values at the current state (accelerations at this input)."""
        z2, z2d, z1, z1d, q = self._z2, self._z2d, self._z1, self._z1d, self._q
        z2dd, z1dd, fd, _ = self._deriv(z2, z2d, z1, z1d, self._zs, q, voltage, force)
        return StepOutput(self.t, z2, z2d, z1, z1d, z2dd, z1dd, z2 - z1, z2d - z1d, fd,
                          z1 - q, self._k1 * (z1 - q), self._static_load)

    def step(self, q0: float, q1: float, voltage: float = 0.0, force: float | None = None) -> StepOutput:
        """Advance one tick dt with road q0 -> q1 (linear), holding the voltage or the force.

        voltage: coil voltage of the damper model (V). force: ideal actuator
        force fd (N, extension +); when given, the damper model is bypassed and
        voltage must be left at 0.
        """
        if force is not None:
            if voltage:
                raise ValueError("step(): give a coil voltage or an ideal force, not both")
            force = float(force)
        v = float(voltage)
        deriv = self._deriv
        n, h = self.substeps, self.h
        hh = 0.5 * h
        h6 = h / 6.0
        q0 = float(q0)
        dq = (float(q1) - q0) / n
        z2, z2d, z1, z1d, zs = self._z2, self._z2d, self._z1, self._z1d, self._zs
        nz = self._nz
        for i in range(n):
            qa = q0 + dq * i
            qm = qa + 0.5 * dq
            qb = qa + dq
            a1, b1, _, s1 = deriv(z2, z2d, z1, z1d, zs, qa, v, force)
            v2a, v1a = z2d + hh * a1, z1d + hh * b1
            a2, b2, _, s2 = deriv(z2 + hh * z2d, v2a, z1 + hh * z1d, v1a,
                                  _axpy(zs, hh, s1) if nz else zs, qm, v, force)
            v2b, v1b = z2d + hh * a2, z1d + hh * b2
            a3, b3, _, s3 = deriv(z2 + hh * v2a, v2b, z1 + hh * v1a, v1b,
                                  _axpy(zs, hh, s2) if nz else zs, qm, v, force)
            v2c, v1c = z2d + h * a3, z1d + h * b3
            a4, b4, _, s4 = deriv(z2 + h * v2b, v2c, z1 + h * v1b, v1c,
                                  _axpy(zs, h, s3) if nz else zs, qb, v, force)
            z2 += h6 * (z2d + 2.0 * (v2a + v2b) + v2c)
            z1 += h6 * (z1d + 2.0 * (v1a + v1b) + v1c)
            z2d += h6 * (a1 + 2.0 * (a2 + a3) + a4)
            z1d += h6 * (b1 + 2.0 * (b2 + b3) + b4)
            if nz:
                zs = tuple(z + h6 * (d1 + 2.0 * (d2 + d3) + d4)
                           for z, d1, d2, d3, d4 in zip(zs, s1, s2, s3, s4))
        self._z2, self._z2d, self._z1, self._z1d, self._zs = z2, z2d, z1, z1d, zs
        self._q = float(q1)
        self.t += self.dt
        return self.output(v, force)

    def run(self, q, voltage=0.0, force=None, reset: bool = True) -> dict:
        """Step the whole road q (one sample per tick), from rest on q[0].

        voltage / force: a constant or one value per tick (len(q) - 1).
        reset=False starts from the current state instead (e.g. after
        set_state(), whose road height should be q[0]).
        Returns arrays of every StepOutput field, len(q) samples each (the
        first is the starting state).
        """
        q = np.asarray(q, dtype=float)
        if q.ndim != 1 or q.size < 2:
            raise ValueError("run(): q must be a 1-D array of at least 2 road samples")
        n = q.size - 1
        if force is not None and np.any(np.asarray(voltage) != 0):
            raise ValueError("run(): give coil voltages or ideal forces, not both")
        volts = _per_tick(voltage, n, "voltage")
        forces = None if force is None else _per_tick(force, n, "force")
        rows = [self.reset(q[0]) if reset else self.output(volts[0] if forces is None else 0.0,
                                                          None if forces is None else forces[0])]
        ql = q.tolist()
        step = self.step
        for i in range(n):
            if forces is None:
                rows.append(step(ql[i], ql[i + 1], voltage=volts[i]))
            else:
                rows.append(step(ql[i], ql[i + 1], force=forces[i]))
        cols = np.array(rows, dtype=float)
        return {name: cols[:, j] for j, name in enumerate(StepOutput._fields)}


def _axpy(zs, h, dzs):
    """zs + h*dzs on tuples of floats (the damper states of an RK4 stage)."""
    return tuple(z + h * d for z, d in zip(zs, dzs))


def _per_tick(value, n, name):
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        return [float(arr)] * n
    if arr.shape != (n,):
        raise ValueError(f"run(): {name} must be a constant or have len(q) - 1 = {n} values, "
                         f"got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"run(): {name} has non-finite values")
    return arr.tolist()
