"""The paper's cost claim: the algebraic damper model against Spencer's
Bouc-Wen, cost per simulated second at equal force accuracy.

Test: the paper's stroke, 15 mm at 2 Hz, from rest, two cycles (1 s), at
1 V and 7 V. Accuracy: every model's force within ACCURACY of the peak
force of its exact solution.
  algebraic  no state: evaluated once per 1 kHz sample, exact (to float32
             rounding) at any sample rate, so that is its cheapest
             setting at any accuracy;
  Bouc-Wen   stiff states integrated by classical RK4: the largest step of
             STEPS whose error against the implicit reference
             (sim.boucwen.step_error, LSODA at rtol 1e-8) stays below
             ACCURACY, measured in this run.
Both models are timed in two tiers, best of `reps` runs over precomputed
stroke samples (the C tier also counted in instructions by callgrind, which
a busy machine does not disturb):
  C       the firmware's mrs_damper_force_f32 once per sample, against the
          fast path's fs_damper_force in an RK4 loop (bench/damper_driver.c);
  Python  a Python loop of scalar calls, as the Python plant makes them: the
          firmware function through cffi, against sim.boucwen.rates in RK4.
"""
from __future__ import annotations

import math
import pathlib
import re
import shutil
import subprocess
import tempfile
import time
from dataclasses import fields

import numpy as np

from bindings._mrsusp import lib
from bindings.firmware import Damper
from sim._fastsim import ffi as fs_ffi
from sim.boucwen import BoucWenParams, rates, rk4_response, step_error
from sim.fv_loops import Stroke

ACCURACY = 0.01          # force error / peak force
STEPS = (200e-6, 100e-6, 50e-6, 25e-6)  # RK4 candidates, s, largest first
SAMPLE_DT = 1e-3         # the algebraic model's sample period, s
T_END = 1.0              # two cycles at 2 Hz, s
VOLTAGES = (1.0, 7.0)


def choose_step(stroke: Stroke) -> tuple[float, float]:
    """(h, worst error/peak) of the largest RK4 step meeting ACCURACY."""
    for h in STEPS:
        with np.errstate(all="ignore"):  # too large a step overflows
            err = float(np.max(step_error(stroke, h, T_END, VOLTAGES)))
        if math.isfinite(err) and err < ACCURACY:
            return h, err
    raise RuntimeError(f"no RK4 step of {STEPS} keeps the Bouc-Wen force error below "
                       f"{ACCURACY:.0%} of the peak")


def _algebraic_samples(stroke: Stroke) -> np.ndarray:
    """(xd, sgn(xdd)) per sample: xdd = -w^2 x, so sgn(xdd) = -sgn(x)."""
    t = np.arange(int(round(T_END / SAMPLE_DT))) * SAMPLE_DT
    x, xd = stroke(t)
    return np.column_stack([xd, -np.sign(x)])


def _boucwen_samples(stroke: Stroke, h: float) -> np.ndarray:
    """(x, xd) on the half-step grid of RK4 at step h."""
    n = int(round(T_END / h))
    x, xd = stroke(np.arange(2 * n + 1) * (0.5 * h))
    return np.column_stack([x, xd])


def _bw_param_values() -> np.ndarray:
    names = [f.name for f in fields(BoucWenParams)]
    c_names = [name for name, _ in fs_ffi.typeof("fs_boucwen_params").fields]
    if names != c_names:
        raise RuntimeError(f"fs_boucwen_params {c_names} does not match BoucWenParams {names}")
    p = BoucWenParams()
    return np.array([getattr(p, name) for name in names])


def _c_run(driver: pathlib.Path, model: str, h: float, stdin: np.ndarray, n: int, v: float,
           reps: int, callgrind: bool = False) -> tuple[float, np.ndarray]:
    """(best seconds per run, forces) of one driver run; under callgrind,
    (instructions executed by the whole process, forces)."""
    with tempfile.TemporaryDirectory() as tmp:
        out, cg = pathlib.Path(tmp) / "f.f64", pathlib.Path(tmp) / "cg.out"
        cmd = [str(driver), model, repr(h), str(n), repr(v), str(reps), str(out)]
        if callgrind:
            cmd = ["valgrind", "--tool=callgrind", f"--callgrind-out-file={cg}"] + cmd
        proc = subprocess.run(cmd, input=np.ascontiguousarray(stdin, dtype="<f8").tobytes(),
                              capture_output=True, timeout=300)
        if proc.returncode != 0:
            raise RuntimeError(f"{driver} {model} failed: {proc.stderr.decode()[-1000:].strip()}")
        forces = np.fromfile(out, dtype="<f8")
        total = re.search(r"^totals:\s+(\d+)", cg.read_text(), re.M) if callgrind else None
    words = proc.stdout.decode().split()
    if len(words) != 2 or words[0] != "best_ns" or forces.size != n:
        raise RuntimeError(f"{driver} {model}: unexpected output {proc.stdout!r}")
    if callgrind:
        if total is None:
            raise RuntimeError(f"no instruction total from callgrind for {driver} {model}")
        return float(total.group(1)), forces
    return float(words[1]) * 1e-9, forces


def _c_instructions(driver, model, h, stdin, n, v) -> float:
    """Instructions of one timed run: 2 runs minus 1 run under callgrind, so
    start-up, reading the stroke and the loader cancel."""
    if shutil.which("valgrind") is None:
        raise RuntimeError("valgrind not found: apt-get install valgrind")
    one, _ = _c_run(driver, model, h, stdin, n, v, 1, callgrind=True)
    two, _ = _c_run(driver, model, h, stdin, n, v, 2, callgrind=True)
    return two - one


def _py_algebraic(samples: list, v: float) -> list:
    state, force = Damper().instance, lib.mrs_damper_force_f32
    return [force(state, xd, sg, v) for xd, sg in samples]


def _py_boucwen(grid: list, h: float, v: float) -> list:
    """Scalar RK4 of the Bouc-Wen states (y, z, u) over the half-step grid."""
    p, hh, h6 = BoucWenParams(), 0.5 * h, h / 6.0
    y, z, u = 0.0, 0.0, v
    out = []
    for k in range(0, len(grid) - 1, 2):
        (xa, xda), (xm, xdm), (xb, xdb) = grid[k], grid[k + 1], grid[k + 2]
        f, y1, z1, u1 = rates(p, False, xa, xda, y, z, u, v)
        out.append(f)
        _, y2, z2, u2 = rates(p, False, xm, xdm, y + hh * y1, z + hh * z1, u + hh * u1, v)
        _, y3, z3, u3 = rates(p, False, xm, xdm, y + hh * y2, z + hh * z2, u + hh * u2, v)
        _, y4, z4, u4 = rates(p, False, xb, xdb, y + h * y3, z + h * z3, u + h * u3, v)
        y += h6 * (y1 + 2.0 * (y2 + y3) + y4)
        z += h6 * (z1 + 2.0 * (z2 + z3) + z4)
        u += h6 * (u1 + 2.0 * (u2 + u3) + u4)
    return out


def _best_of(fn, reps: int) -> tuple[float, object]:
    best, result = math.inf, None
    for _ in range(reps):
        t0 = time.perf_counter()
        result = fn()
        best = min(best, time.perf_counter() - t0)
    return best, result


def measure(driver: pathlib.Path, reps_c: int = 20, reps_py: int = 3) -> dict:
    stroke = Stroke(freq=2.0)
    h, err = choose_step(stroke)
    alg, grid = _algebraic_samples(stroke), _boucwen_samples(stroke, h)
    n_alg, n_bw = alg.shape[0], grid.shape[0] // 2
    _, ref = rk4_response(stroke, T_END, h, VOLTAGES)  # numpy RK4: the C and Python loops' check
    bw_stdin = np.concatenate([_bw_param_values(), grid.ravel()])
    cost = {"c_alg": 0.0, "c_bw": 0.0, "py_alg": 0.0, "py_bw": 0.0, "ci_alg": 0.0, "ci_bw": 0.0}
    same = 0.0  # max |loop force - numpy RK4 force| / peak over both tiers
    alg_list, grid_list = alg.tolist(), grid.tolist()
    for j, v in enumerate(VOLTAGES):
        peak = np.abs(ref[:, j]).max()
        t, _ = _c_run(driver, "algebraic", SAMPLE_DT, alg, n_alg, v, reps_c)
        cost["c_alg"] += t
        t, f = _c_run(driver, "boucwen", h, bw_stdin, n_bw, v, reps_c)
        cost["c_bw"] += t
        same = max(same, np.abs(f - ref[:n_bw, j]).max() / peak)
        cost["ci_alg"] += _c_instructions(driver, "algebraic", SAMPLE_DT, alg, n_alg, v)
        cost["ci_bw"] += _c_instructions(driver, "boucwen", h, bw_stdin, n_bw, v)
        t, _ = _best_of(lambda: _py_algebraic(alg_list, v), reps_py)
        cost["py_alg"] += t
        t, f = _best_of(lambda: _py_boucwen(grid_list, h, v), reps_py)
        cost["py_bw"] += t
        same = max(same, np.abs(np.array(f) - ref[:n_bw, j]).max() / peak)
    if same > 1e-9:
        raise RuntimeError(f"the timed Bouc-Wen loops differ from sim.boucwen.rk4_response by "
                           f"{same:.1e} of the peak force: not the same computation")
    per_s = {k: v / (len(VOLTAGES) * T_END) for k, v in cost.items()}  # per simulated s
    return {
        "damper_test": "15 mm at 2 Hz from rest, 2 cycles, 1 V and 7 V",
        "damper_accuracy_target": ACCURACY,
        "boucwen_rk4_step_s": h,
        "boucwen_rk4_error_vs_peak": err,
        "algebraic_sample_s": SAMPLE_DT,
        "algebraic_c_us_per_sim_s": per_s["c_alg"] * 1e6,
        "boucwen_c_us_per_sim_s": per_s["c_bw"] * 1e6,
        "algebraic_py_us_per_sim_s": per_s["py_alg"] * 1e6,
        "boucwen_py_us_per_sim_s": per_s["py_bw"] * 1e6,
        "algebraic_c_instructions_per_sim_s": per_s["ci_alg"],
        "boucwen_c_instructions_per_sim_s": per_s["ci_bw"],
        "algebraic_vs_boucwen_speedup": per_s["c_bw"] / per_s["c_alg"],
        "algebraic_vs_boucwen_instructions_ratio": per_s["ci_bw"] / per_s["ci_alg"],
        "algebraic_vs_boucwen_speedup_python": per_s["py_bw"] / per_s["py_alg"],
    }
