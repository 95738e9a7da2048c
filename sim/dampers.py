"""Damper models for the quarter-car plant, all behind one small protocol.

The plant (`sim.quarter_car.QuarterCar`) integrates a damper's internal states
jointly with the body and wheel states inside its RK4 step, so a stiff model
with states (Spencer's modified Bouc-Wen, `sim.boucwen`) drops in next to the
algebraic ones here.
"""
from __future__ import annotations

import math
from typing import Protocol, Sequence, runtime_checkable

import numpy as np

from bindings._mrsusp import lib
from bindings.firmware import Damper as FirmwareDamper


@runtime_checkable
class DamperModel(Protocol):
    """What the plant needs from a damper.

    n_states
        Number of internal states integrated with the plant (0: algebraic).
    initial_state() -> np.ndarray
        The states at rest, shape (n_states,). The plant takes the force at
        x = xd = xdd = 0, V = 0 and these states as the damper's static force
        (e.g. accumulator preload), carried in the static equilibrium.
    force(x, xd, xdd, v, zs) -> (fd, dzs)
        x, xd, xdd: stroke (m), stroke rate (m/s) and stroke acceleration
        (m/s^2), extension positive; v: coil voltage (V), held over the tick;
        zs: the current internal states, a sequence of n_states floats (the
        plant passes a tuple of Python floats for speed). Returns the force
        fd in N (positive in extension: -fd on the body, +fd on the wheel)
        and d(zs)/dt as a sequence of n_states floats.
        xdd depends on fd itself, so the plant passes the stroke acceleration
        of its previous derivative evaluation (0 right after reset). The
        algebraic models use only its sign (the hysteresis switch of eq. (1)),
        optionally smoothed (AlgebraicDamper.xdd_eps).
    """

    n_states: int

    def initial_state(self) -> np.ndarray: ...

    def force(self, x: float, xd: float, xdd: float, v: float,
              zs: Sequence[float]) -> tuple[float, Sequence[float]]: ...


_NO_STATES: tuple = ()


class NoDamper:
    """fd = 0: the passive car (only c2 and k2), or the active car's actuator slot."""

    n_states = 0

    def initial_state(self) -> np.ndarray:
        return np.zeros(0)

    def force(self, x, xd, xdd, v, zs):
        return 0.0, _NO_STATES


class LinearDamper:
    """fd = c * xd, independent of voltage (a passive reference damper)."""

    n_states = 0

    def __init__(self, c: float):
        c = float(c)
        if not (math.isfinite(c) and c >= 0.0):
            raise ValueError(f"LinearDamper: c must be finite and >= 0 N s/m, got {c}")
        self.c = c

    def initial_state(self) -> np.ndarray:
        return np.zeros(0)

    def force(self, x, xd, xdd, v, zs):
        return self.c * xd, _NO_STATES


class AlgebraicDamper:
    """The firmware's algebraic MR damper model, eq. (1) or (2), in the plant.

    The force is the firmware's own C function (`mrs_damper_force_f32`,
    float32), built and validated by `bindings.firmware.Damper`, so the plant
    and the ECU's embedded estimator share one set of equations and
    parameters. `params`/`overrides` are passed straight through (e.g.
    `AlgebraicDamper(model=1)` for eq. (1), `AlgebraicDamper(**{"fy.a": 900})`).

    The hysteresis branch is sgn(xdd) (xdd_eps = 0, the paper's model), or
    tanh(xdd/xdd_eps) to smooth the switch (xdd_eps in m/s^2). Either way xdd
    is the plant's previous evaluation: the branch force changes xdd by about
    2/pi*fy*atan(k*xd0)/mu (~6 m/s^2 at 2 V), so near xdd = 0 the model in a
    closed loop switches branch back and forth (a relay; it chatters at the
    substep rate rather than settling on one branch).

    branch_tau > 0 (s) makes the branch weight b a state that follows the
    switch through a first-order lag, db/dt = (branch(xdd) - b)/tau,
    integrated with the plant: the relay then slides instead of chattering,
    and a car at rest stays at rest at any voltage. tau = 5 ms with
    xdd_eps = 1 m/s^2 changes the RMS body acceleration on a class C road by
    0.4 % and removes the chatter (docs/physics.md).
    """

    def __init__(self, params=None, xdd_eps: float = 0.0, branch_tau: float = 0.0, **overrides):
        for name, value in (("xdd_eps", xdd_eps), ("branch_tau", branch_tau)):
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
                raise ValueError(f"AlgebraicDamper: {name} must be a finite number >= 0, "
                                 f"got {value!r}")
        self.firmware = FirmwareDamper(params, **overrides)
        self.xdd_eps = float(xdd_eps)
        self.branch_tau = float(branch_tau)
        self.n_states = 1 if branch_tau > 0 else 0
        self._xdd_scale = 1.0 / xdd_eps if xdd_eps > 0 else 0.0
        self._tau_inv = 1.0 / branch_tau if branch_tau > 0 else 0.0
        # The scalar C call, bound once: the Damper wrapper's array evaluation
        # would cost ~10x more per call than the model itself in the RK4 loop.
        self._state = self.firmware.instance
        self._force = lib.mrs_damper_force_f32

    @property
    def params(self) -> dict:
        return self.firmware.params

    def initial_state(self) -> np.ndarray:
        return np.zeros(self.n_states)

    def branch(self, xdd: float) -> float:
        """The hysteresis branch weight in [-1, 1] that the C function takes."""
        if self._xdd_scale:
            return math.tanh(xdd * self._xdd_scale)
        return 1.0 if xdd > 0.0 else (-1.0 if xdd < 0.0 else 0.0)

    def force(self, x, xd, xdd, v, zs):
        if self.n_states:
            b = zs[0]
            return self._force(self._state, xd, b, v), ((self.branch(xdd) - b) * self._tau_inv,)
        return self._force(self._state, xd, self.branch(xdd), v), _NO_STATES
