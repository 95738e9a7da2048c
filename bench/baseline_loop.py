"""Benchmark baseline only, not a model of record: the semi-active closed
loop on the algebraic plant written in plain Python floats (NumPy only for
the road and the record), with no compiled code in the loop.

It is the loop of sim.closed_loop.run(scenario, "semi-active") re-written
by hand: the firmware's laws (estimator, skyhook SMC, eq. (2) damper
estimate, voltage law) in float64 instead of the firmware's float32, and
the quarter car of sim.quarter_car with the lagged-branch algebraic damper
of sim.dampers, RK4 with the scenario's substeps. Every number is read
from the firmware's defaults or the scenario. `plant_rhs` is also the right-
hand side that bench/ivp_loop.py gives to scipy's solve_ivp. Noise-free,
unquantised sensors without a stroke sensor only (the benchmark scenario).
"""
from __future__ import annotations

import math

import numpy as np

from bindings._mrsusp import lib
from bindings.firmware import default_params, struct_to_dict
from sim.scenario import Scenario

TWO_PI = 2.0 * math.pi


def check_scenario(scenario: Scenario) -> None:
    s = scenario.sensors
    if s.noisy or s.accel_lsb or s.stroke_lsb or scenario.stroke_sensor:
        raise ValueError("the baseline loop covers noise-free, unquantised sensors without a "
                         "stroke sensor only")
    if scenario.plant_damper != "algebraic" or scenario.branch_tau <= 0 or scenario.branch_xdd_eps <= 0:
        raise ValueError("the baseline loop covers the algebraic plant with a lagged, smoothed branch")


class DamperModel:
    """Eq. (1)/(2) in float64. `at(v)` binds the voltage, held over a tick:
    the sigmoids and the gain of V are then computed once per tick."""

    def __init__(self, p: dict):
        self.p = p
        self.eq2 = p["model"] == lib.MRS_DAMPER_EQ2
        self.inv_h0 = 1.0 / self._h(0.0) if self.eq2 else 1.0

    def _h(self, v):
        p = self.p
        return (1.0 + p["g_k2"] * math.exp(-p["g_a2"] * (v - p["g_i0"]))) ** (-p["g_p"])

    @staticmethod
    def _sig(s, v):
        return s["a"] / (1.0 + s["b"] * math.exp(-s["c"] * (v - s["d"])))

    def at(self, v: float):
        """force(xd, branch) at coil voltage v."""
        p = self.p
        gain = self._h(v) * self.inv_h0 if self.eq2 else 1.0
        f0, fy, k = self._sig(p["f0"], v), 2.0 / math.pi * self._sig(p["fy"], v), self._sig(p["k"], v)
        cb, xd0, atan = p["cb"], p["xd0"], math.atan
        return lambda xd, sg: gain * (f0 + cb * xd + fy * atan(k * (xd + xd0 * min(max(sg, -1.0), 1.0))))


class Ecu:
    """mrs_ecu_step_f32 without a stroke sensor, in float64."""

    def __init__(self, overrides: dict):
        p = struct_to_dict(default_params(**overrides)[0])
        est, smc, vl = p["est"], p["smc"], p["vlaw"]
        self.dt, self.acc_limit, self.v_failsafe = p["dt"], p["acc_limit"], p["v_failsafe"]
        self.a_hp = math.exp(-TWO_PI * est["hp_hz"] * self.dt)
        self.a_lp = 1.0 - math.exp(-TWO_PI * est["xdd_lp_hz"] * self.dt)
        self.deadband = est["deadband"]
        self.lam, self.c0, self.inv_delta = smc["lambda"], smc["c0"], 1.0 / smc["delta"]
        self.sdot_alpha = 1.0 - math.exp(-TWO_PI * smc["sdot_filter_hz"] * self.dt)
        self.g, self.b, self.vmin, self.vmax = vl["g"], vl["b"], vl["vmin"], vl["vmax"]
        self.damper = DamperModel(p["damper"])
        self.v_prev = self.v_failsafe
        self.primed = False
        self.bu = self.bacc = self.bvel = self.su = self.sacc = self.svel = 0.0
        self.xdd_lp = self.sgn = self.s = self.sdot = 0.0

    def step(self, body: float, wheel: float) -> float:
        lim = self.acc_limit
        if not (-lim <= body <= lim and -lim <= wheel <= lim):
            self.v_prev = self.v_failsafe
            return self.v_prev
        xdd_raw = body - wheel
        a, dt = self.a_hp, self.dt
        if not self.primed:  # high-passes start from the first sample; s has no history
            self.bu, self.su = body, xdd_raw
        self.bacc = a * (self.bacc + body - self.bu)
        self.bu = body
        self.bvel = a * self.bvel + dt * self.bacc
        self.sacc = a * (self.sacc + xdd_raw - self.su)
        self.su = xdd_raw
        self.svel = a * self.svel + dt * self.sacc
        self.xdd_lp += self.a_lp * (self.sacc - self.xdd_lp)
        if self.xdd_lp > self.deadband:
            self.sgn = 1.0
        elif self.xdd_lp < -self.deadband:
            self.sgn = -1.0
        s = self.bacc + self.lam * self.bvel
        if self.primed:
            self.sdot += self.sdot_alpha * ((s - self.s) / dt - self.sdot)
        self.s, self.primed = s, True
        fc = -self.c0 * math.tanh(s * self.inv_delta) if s * self.sdot > 0.0 else 0.0
        fd = self.damper.at(self.v_prev)(self.svel, self.sgn)
        demand = self.g * (fc - self.b * fd) * (1.0 if fd > 0.0 else (-1.0 if fd < 0.0 else 0.0))
        v = self.vmin if not demand > self.vmin else min(demand, self.vmax)
        self.v_prev = v
        return v


def plant_rhs(scenario: Scenario):
    """rhs(v) binds a held voltage and gives
    deriv(z2, z2d, z1, z1d, b, q) -> (z2dd, z1dd, fd, db). As in
    sim.quarter_car, the branch follows the stroke acceleration of the
    previous evaluation, kept in a one-element list."""
    car = scenario.car
    damper = DamperModel(struct_to_dict(default_params()[0])["damper"])
    m2i, m1i, k2, k1 = 1.0 / car.m2, 1.0 / car.m1, car.k2, car.k1
    c2, fr = car.c2_effective, car.Fr if car.friction else 0.0
    vepsi, xddi, taui = 1.0 / car.v_eps, 1.0 / scenario.branch_xdd_eps, 1.0 / scenario.branch_tau
    fd_rest = damper.at(0.0)(0.0, 0.0)
    last_xdd = [0.0]
    tanh = math.tanh

    def rhs(v):
        force = damper.at(v)

        def deriv(z2, z2d, z1, z1d, b, q):
            x, xd = z2 - z1, z2d - z1d
            fd = force(xd, b)
            db = (tanh(last_xdd[0] * xddi) - b) * taui
            fs = k2 * x + c2 * xd + fr * tanh(xd * vepsi) + (fd - fd_rest)
            z2dd = -fs * m2i
            z1dd = (fs - k1 * (z1 - q)) * m1i
            last_xdd[0] = z2dd - z1dd
            return z2dd, z1dd, fd, db
        return deriv

    return rhs


def run(scenario: Scenario) -> dict:
    """The whole run: plant record arrays (z2dd, x, tyre_load, ...) per tick."""
    check_scenario(scenario)
    ecu = Ecu(scenario.ecu_overrides())
    rhs = plant_rhs(scenario)
    dt, n_sub = scenario.dt, scenario.n_substeps
    g = scenario.car.g if scenario.sensors.gravity else 0.0
    bias_b, bias_w = scenario.sensors.body_bias, scenario.sensors.wheel_bias
    _, q = scenario.road.generate(dt)
    q = q.tolist()
    h = dt / n_sub
    hh, h6 = 0.5 * h, h / 6.0
    z2 = z1 = q[0]
    z2d = z1d = b = 0.0
    z2dd, z1dd, _, _ = rhs(0.0)(z2, z2d, z1, z1d, b, q[0])
    rows = [(z2dd, z2 - z1, z1 - q[0])]
    for k in range(len(q) - 1):
        deriv = rhs(ecu.step(z2dd + g + bias_b, z1dd + g + bias_w))
        dq = (q[k + 1] - q[k]) / n_sub
        for i in range(n_sub):
            qa = q[k] + dq * i
            qm, qb = qa + 0.5 * dq, qa + dq
            a1, c1, _, s1 = deriv(z2, z2d, z1, z1d, b, qa)
            v2a, v1a = z2d + hh * a1, z1d + hh * c1
            a2, c2, _, s2 = deriv(z2 + hh * z2d, v2a, z1 + hh * z1d, v1a, b + hh * s1, qm)
            v2b, v1b = z2d + hh * a2, z1d + hh * c2
            a3, c3, _, s3 = deriv(z2 + hh * v2a, v2b, z1 + hh * v1a, v1b, b + hh * s2, qm)
            v2c, v1c = z2d + h * a3, z1d + h * c3
            a4, c4, _, s4 = deriv(z2 + h * v2b, v2c, z1 + h * v1b, v1c, b + h * s3, qb)
            z2 += h6 * (z2d + 2.0 * (v2a + v2b) + v2c)
            z1 += h6 * (z1d + 2.0 * (v1a + v1b) + v1c)
            z2d += h6 * (a1 + 2.0 * (a2 + a3) + a4)
            z1d += h6 * (c1 + 2.0 * (c2 + c3) + c4)
            b += h6 * (s1 + 2.0 * (s2 + s3) + s4)
        z2dd, z1dd, _, _ = deriv(z2, z2d, z1, z1d, b, q[k + 1])  # the sensors' next sample
        rows.append((z2dd, z2 - z1, z1 - q[k + 1]))
    cols = np.array(rows)
    return {"z2dd": cols[:, 0], "x": cols[:, 1], "tyre_load": scenario.car.k1 * cols[:, 2],
            "static_load": np.full(len(rows), scenario.car.static_load)}
