"""Benchmark baseline only: the closed loop of bench/baseline_loop.py with
scipy's solve_ivp as the plant integrator instead of fixed-step RK4.

The controller is sampled at the 1 kHz tick and its voltage held over the
tick (zero-order hold), so the plant is integrated tick by tick: one
solve_ivp call per tick, from the state at the tick's start to its end,
with the road linear in time within the tick, as in sim.quarter_car.
RK45 (explicit, adaptive) at rtol 1e-6, atol 1e-9: the plant is not stiff
at this tick, and an implicit method would only add Jacobian work.
"""
from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

from bench.baseline_loop import Ecu, check_scenario, plant_rhs
from sim.scenario import Scenario

METHOD, RTOL, ATOL = "RK45", 1e-6, 1e-9


def run(scenario: Scenario) -> dict:
    """The whole run: plant record arrays per tick, as baseline_loop.run."""
    check_scenario(scenario)
    ecu = Ecu(scenario.ecu_overrides())
    rhs = plant_rhs(scenario)
    dt = scenario.dt
    g = scenario.car.g if scenario.sensors.gravity else 0.0
    bias_b, bias_w = scenario.sensors.body_bias, scenario.sensors.wheel_bias
    _, q = scenario.road.generate(dt)
    q = q.tolist()
    y = [q[0], 0.0, q[0], 0.0, 0.0]  # z2, z2d, z1, z1d, branch state
    z2dd, z1dd, _, _ = rhs(0.0)(*y, q[0])
    rows = [(z2dd, y[0] - y[2], y[2] - q[0])]
    for k in range(len(q) - 1):
        deriv = rhs(ecu.step(z2dd + g + bias_b, z1dd + g + bias_w))
        q0, slope = q[k], (q[k + 1] - q[k]) / dt

        def fun(t, s, deriv=deriv, q0=q0, slope=slope):
            a2, a1, _, db = deriv(s[0], s[1], s[2], s[3], s[4], q0 + slope * t)
            return [s[1], a2, s[3], a1, db]

        sol = solve_ivp(fun, (0.0, dt), y, method=METHOD, rtol=RTOL, atol=ATOL)
        if not sol.success:
            raise RuntimeError(f"solve_ivp failed at tick {k}: {sol.message}")
        y = sol.y[:, -1].tolist()
        z2dd, z1dd, _, _ = deriv(*y, q[k + 1])
        rows.append((z2dd, y[0] - y[2], y[2] - q[k + 1]))
    cols = np.array(rows)
    return {"z2dd": cols[:, 0], "x": cols[:, 1], "tyre_load": scenario.car.k1 * cols[:, 2],
            "static_load": np.full(len(rows), scenario.car.static_load)}
