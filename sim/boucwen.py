"""Modified Bouc-Wen MR damper (Spencer, Dyke, Sain, Carlson 1997): the
simulation-only reference model the paper calls accurate but expensive.

    F   = c1*yd + k1*(x - x0)
    yd  = (alpha*z + c0*xd + k0*(x - y)) / (c0 + c1)
    zd  = -gamma*|xd - yd|*z*|z|^(n-1) - beta*(xd - yd)*|z|^n + A*(xd - yd)
    alpha = alpha_a + alpha_b*u,  c0 = c0a + c0b*u,  c1 = c1a + c1b*u
    ud  = -eta*(u - v)

Signs: x is the stroke (extension +) and F is positive in extension, the same
convention as the firmware (a passive damper gives F = c*xd); Spencer's F is
the force resisting the imposed motion, so no sign flip is needed.

Static offset: k1*(x - x0) holds the accumulator preload -k1*x0 = -71.5 N (the
gas pushes the rod out, i.e. a compression-sign force at rest). Our strokes are
measured from static equilibrium, where that preload is carried by the static
set-up (like gravity), so by default (`preload=False`) the constant is dropped
and only the k1*x stiffness stays: F = 0 at rest at x = 0, as a load cell tared
with the damper at rest at mid-stroke reads. `preload=True` keeps Spencer's
full k1*(x - x0).

Stiffness: dz/dt has a Jacobian of about -(gamma + beta)*2|z||xd - yd| -
A*alpha/(c0 + c1), i.e. -2e4 1/s at 0.19 m/s and 7 V, growing with stroke rate.
`prescribed_response` integrates it implicitly (LSODA by default, which
switches to BDF when stiff; Radau gives the same forces to 1e-7 of the peak)
as the reference; `BoucWenDamper` is the form a plant integrates with its own
fixed-step RK4. Measured RK4 force error against that reference (max over two
cycles from rest, relative to the peak force, worst of 1 and 7 V;
`python -m sim.boucwen` reprints it):

    15 mm at  2 Hz (0.19 m/s): h = 100 us 5.9e-3, 50 us 2.4e-4, 25 us 1.3e-5
    15 mm at 10 Hz (0.94 m/s): h =  50 us 0.39 (unusable), 25 us 9.5e-3,
                               12.5 us 4.0e-4, 10 us 1.4e-4

The step needed scales with 1/max|xd|: h*max|xd| <= 1e-5 m keeps the error
near 3e-4 of the peak force, so a plant with stroke rates up to 1 m/s needs
h <= 10 us.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np


@dataclass(frozen=True)
class BoucWenParams:
    """Spencer et al. (1997) published values, converted to SI."""
    c0a: float = 2100.0       # N s/m
    c0b: float = 350.0        # N s/(m V)
    k0: float = 4690.0        # N/m
    c1a: float = 28300.0      # N s/m
    c1b: float = 295.0        # N s/(m V)
    k1: float = 500.0         # N/m, accumulator stiffness
    x0: float = 0.143         # m, initial displacement of k1 (accumulator preload)
    alpha_a: float = 14000.0  # N/m
    alpha_b: float = 69500.0  # N/(m V)
    gamma: float = 3.63e6     # 1/m^2
    beta: float = 3.63e6      # 1/m^2
    A: float = 301.0
    n: float = 2.0
    eta: float = 190.0        # 1/s, coil/current-driver lag


def rates(p: BoucWenParams, preload: bool, x, xd, y, z, u, v):
    """(F, yd, zd, ud) for floats or equal-shape arrays (no numpy calls: plain
    float arithmetic keeps the per-step cost of a Python RK4 loop low)."""
    alpha = p.alpha_a + p.alpha_b * u
    c0 = p.c0a + p.c0b * u
    c1 = p.c1a + p.c1b * u
    yd = (alpha * z + c0 * xd + p.k0 * (x - y)) / (c0 + c1)
    r = xd - yd
    az = abs(z)
    zd = -p.gamma * abs(r) * z * az ** (p.n - 1.0) - p.beta * r * az ** p.n + p.A * r
    ud = -p.eta * (u - v)
    spring = p.k1 * (x - p.x0) if preload else p.k1 * x
    return c1 * yd + spring, yd, zd, ud


class BoucWenDamper:
    """Plant damper: states (y, z, u) integrated by the plant with its own
    fixed-step RK4; h*max|xd| <= 1e-5 m (10 us up to 1 m/s, module docstring)."""
    n_states = 3

    def __init__(self, params: BoucWenParams | None = None, preload: bool = False):
        self.params = BoucWenParams() if params is None else params
        self.preload = preload

    def initial_state(self, v: float = 0.0) -> np.ndarray:
        """At rest at x = 0 with the coil settled at voltage v."""
        return np.array([0.0, 0.0, v])

    def force(self, x, xd, xdd, v, zs):
        """(fd, d(zs)/dt); xdd is unused (the Bouc-Wen state carries the
        hysteresis that the algebraic models take from sgn(xdd))."""
        y, z, u = zs
        f, yd, zd, ud = rates(self.params, self.preload, x, xd, y, z, u, v)
        return f, (yd, zd, ud)  # a tuple: the plant's RK4 loop runs on plain floats


Stroke = Callable[[float], tuple]  # t -> (x, xd)


def prescribed_response(stroke: Stroke, t_eval: np.ndarray, v: float,
                        params: BoucWenParams | None = None, preload: bool = False,
                        method: str = "LSODA", rtol: float = 1e-8,
                        atol: float = 1e-11) -> np.ndarray:
    """Force at t_eval for a prescribed stroke, from rest at t = 0 with the
    coil settled at v; implicit integration with tight tolerances (atol in m
    against y ~ 1e-2 m and z ~ 6e-3 m)."""
    p = BoucWenParams() if params is None else params

    def fun(t, s):
        x, xd = stroke(t)
        _, yd, zd, ud = rates(p, preload, x, xd, s[0], s[1], s[2], v)
        return (yd, zd, ud)

    t_eval = np.asarray(t_eval, dtype=float)
    from scipy.integrate import solve_ivp  # here: scipy costs seconds at start-up in the vcan guest

    sol = solve_ivp(fun, (0.0, float(t_eval[-1])), [0.0, 0.0, v], method=method,
                    t_eval=t_eval, rtol=rtol, atol=atol)
    if not sol.success:
        raise RuntimeError(f"Bouc-Wen integration failed: {sol.message}")
    x, xd = stroke(t_eval)
    return rates(p, preload, x, xd, sol.y[0], sol.y[1], sol.y[2], v)[0]


def rk4_response(stroke: Stroke, t_end: float, h: float, voltages,
                 params: BoucWenParams | None = None,
                 preload: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Fixed-step RK4 of BoucWenDamper under a prescribed stroke, all voltages
    at once (states as arrays). Returns t (k*h) and F of shape (len(t), n_v)."""
    damper = BoucWenDamper(params, preload)
    vs = np.asarray(voltages, dtype=float)
    n = int(round(t_end / h))
    s = np.stack([np.zeros_like(vs), np.zeros_like(vs), vs.copy()])
    t = np.arange(n + 1) * h
    out = np.empty((n + 1, vs.size))

    def deriv(tk, sk):
        x, xd = stroke(tk)
        f, dzs = damper.force(x, xd, 0.0, vs, sk)
        return f, np.asarray(dzs)

    for k in range(n):
        f1, d1 = deriv(t[k], s)
        out[k] = f1
        f2, d2 = deriv(t[k] + 0.5 * h, s + 0.5 * h * d1)
        f3, d3 = deriv(t[k] + 0.5 * h, s + 0.5 * h * d2)
        f4, d4 = deriv(t[k] + h, s + h * d3)
        s = s + (h / 6.0) * (d1 + 2.0 * d2 + 2.0 * d3 + d4)
    out[n] = deriv(t[n], s)[0]
    return t, out


def step_error(stroke: Stroke, h: float, t_end: float, voltages=(1.0, 7.0),
               params: BoucWenParams | None = None) -> np.ndarray:
    """Max |F_rk4 - F_ref| / max |F_ref| per voltage: how good step h is."""
    t, f = rk4_response(stroke, t_end, h, voltages, params)
    out = []
    for j, v in enumerate(voltages):
        ref = prescribed_response(stroke, t, v, params)
        out.append(np.abs(f[:, j] - ref).max() / np.abs(ref).max())
    return np.array(out)


if __name__ == "__main__":
    # The step study of the module docstring: python -m sim.boucwen
    from sim.fv_loops import Stroke as Sine
    for freq, steps in ((2.0, (100e-6, 50e-6, 25e-6)), (10.0, (50e-6, 25e-6, 12.5e-6, 10e-6))):
        for h in steps:
            err = step_error(Sine(freq=freq), h, 2.0 / freq)
            print(f"15 mm at {freq:4.1f} Hz, h = {h * 1e6:5.1f} us: "
                  f"error/peak {err[0]:.2e} (1 V), {err[1]:.2e} (7 V)")
