"""Identify the firmware's eq. (1)/(2) damper parameters from measured
force-stroke data by bounded nonlinear least squares.

Every force the optimizer sees is computed by the firmware's own C function
(bindings.firmware.Damper, float32), so the fitted set is exactly what the ECU
runs. Fitted per model (the rest held at the firmware defaults):

    eq1: cb, xd0, and a, b, c of each sigmoid f0(V), fy(V), k(V)
    eq2: the same plus g_k2, g_a2, g_p of g(V)

Held: in a/(1 + b exp(-c (V - d))) only b*exp(c*d) matters, so d stays at its
default and b is fitted; likewise g(V) depends on k2 and I0 only through
k2*exp(a2*I0), so I0 stays at its default and k2 is fitted.

Objective: each run's residual is divided by the run's peak |F| and by
sqrt(its sample count), so the cost is the sum over runs of the squared RMS
error in % of peak: the 1 V loop counts as much as the 7 V loop (the ECU's
voltage law works below 2 V).

Start: each run alone is fitted with voltage-constant parameters (from a
first guess read off the loop: post-yield line, zero crossings of each
branch); the sigmoids are fitted to those per-run values; then the joint fit.
eq2 starts both from the eq1 result (with g ~ 1) and from g(V) fitted to the
per-run viscous slopes; the better result is kept.
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares
from scipy.signal import savgol_filter

from bindings._mrsusp import lib
from bindings.firmware import Damper

MODELS = {"eq1": lib.MRS_DAMPER_EQ1, "eq2": lib.MRS_DAMPER_EQ2}
SIGMOIDS = ("f0", "fy", "k")
EQ1_NAMES = ("cb", "xd0") + tuple(f"{s}.{c}" for s in SIGMOIDS for c in "abc")
G_NAMES = ("g_k2", "g_a2", "g_p")
HELD = ("f0.d", "fy.d", "k.d", "g_i0")
# Bounds: the firmware's validity (a, b, c, k2, a2, p >= 0; a2 <= 5; p <= 10)
# narrowed to physically sensible ranges; k2 <= 1e3 keeps h(0) above float32
# underflow at p = 10.
BOUNDS = {"cb": (0.0, 1e5), "xd0": (-1.0, 1.0), "a": (0.0, 1e5), "b": (0.0, 1e4),
          "c": (0.0, 20.0), "g_k2": (0.0, 1e3), "g_a2": (0.0, 5.0), "g_p": (0.0, 10.0)}
# The firmware computes in float32: finite-difference steps must be far above
# its 1e-7 resolution (relative step 1e-3, central differences).
DIFF = {"jac": "3-point", "diff_step": 1e-3}


class DataError(ValueError):
    """The measured data cannot be used (the message says why)."""


@dataclass
class TestData:
    """Samples of one or more constant-voltage runs; `run` indexes the run."""
    t: np.ndarray
    x: np.ndarray
    v: np.ndarray
    force: np.ndarray
    xd: np.ndarray
    sgn_xdd: np.ndarray
    run: np.ndarray
    deriv: str = ""

    @property
    def runs(self) -> list[np.ndarray]:
        return [np.flatnonzero(self.run == r) for r in np.unique(self.run)]


def split_runs(t: np.ndarray, v: np.ndarray, vstep: float = 0.25) -> np.ndarray:
    """Run index per sample: a new run starts where time stops increasing or
    the voltage steps by more than vstep."""
    new = np.zeros(t.size, dtype=bool)
    new[1:] = (np.diff(t) <= 0.0) | (np.abs(np.diff(v)) > vstep)
    return np.cumsum(new)


def prepare(t, x, v, force, xd=None, xdd=None, window: float = 0.02) -> TestData:
    """Per-run stroke rate and sign of stroke acceleration. Missing columns
    are derived from x by a cubic Savitzky-Golay filter over `window` seconds
    (exact for cubics; at 2 Hz and 20 ms its velocity gain is 1 - 2e-6),
    which needs uniform sampling within each run."""
    t, x, v, force = (np.asarray(a, dtype=float) for a in (t, x, v, force))
    run = split_runs(t, v)
    for r in np.unique(run):
        if not np.any(force[run == r]):
            raise DataError(f"run {r + 1} (from t = {t[run == r][0]:g} s): the force is all zero")
    vel = np.empty_like(x) if xd is None else np.asarray(xd, dtype=float)
    acc = np.empty_like(x) if xdd is None else np.asarray(xdd, dtype=float)
    notes = []
    for r in np.unique(run):
        i = np.flatnonzero(run == r)
        if xd is not None and xdd is not None:
            continue
        if i.size < 10:
            raise DataError(f"run {r + 1} (from t = {t[i[0]]:g} s) has {i.size} samples")
        dt = np.diff(t[i])
        if np.ptp(dt) > 0.01 * dt.mean():
            raise DataError(f"run {r + 1} (from t = {t[i[0]]:g} s): sampling is not uniform; "
                            "resample it, or give velocity and acceleration columns")
        n = int(round(window / dt.mean())) // 2 * 2 + 1
        if n < 5 or n > i.size:
            raise DataError(f"run {r + 1}: a {window * 1e3:g} ms derivative window is {n} "
                            f"samples for {i.size} samples at {1 / dt.mean():g} Hz; "
                            "change --deriv-window")
        if xd is None:
            vel[i] = savgol_filter(x[i], n, 3, deriv=1, delta=dt.mean())
        if xdd is None:
            acc[i] = savgol_filter(x[i], n, 3, deriv=2, delta=dt.mean())
        notes.append(n)
    deriv = (f"cubic Savitzky-Golay, {window * 1e3:g} ms ({min(notes)}-{max(notes)} samples)"
             if notes else "from the file")
    return TestData(t, x, v, force, vel, np.sign(acc), run, deriv)


def damper(model: str, params: dict) -> Damper:
    """The firmware model with dotted-name overrides."""
    return Damper(model=MODELS[model], **params)


def _bounds(names):
    lo, hi = zip(*(BOUNDS.get(n, BOUNDS.get(n.split(".")[-1])) for n in names))
    return np.array(lo), np.array(hi)


def _solve(fun, names, x0, **kw):
    lo, hi = _bounds(names)
    x0 = np.clip(np.asarray(x0, dtype=float), lo, hi)
    return least_squares(fun, x0, bounds=(lo, hi), x_scale="jac", tr_solver="lsmr", **DIFF, **kw)


def _constant_params(theta) -> dict:
    """Voltage-constant eq. (1): every sigmoid flat (b = 0, value a)."""
    f0, cb, fy, k, xd0 = theta
    return {"cb": cb, "xd0": xd0, "f0.a": f0, "f0.b": 0.0, "fy.a": fy, "fy.b": 0.0,
            "k.a": k, "k.b": 0.0}


def _first_guess(xd, sg, f):
    """f0, cb, fy, k, xd0 read off one loop: the post-yield line
    F = f0 + cb*xd + fy*sgn(xd) over |xd| > half the peak, then each branch's
    zero crossing of F - f0 (at xd = -xd0*sgn(xdd)) and its slope there."""
    vmax = np.abs(xd).max()
    post = np.abs(xd) > 0.5 * vmax
    A = np.column_stack([np.ones(post.sum()), xd[post], np.sign(xd[post])])
    f0, cb, fy = np.linalg.lstsq(A, f[post], rcond=None)[0]
    fy = max(fy, 1e-3 * np.abs(f).max())
    near = np.abs(f - f0) < 0.3 * fy
    if near.sum() < 4:
        return max(f0, 0.0), max(cb, 0.0), fy, 2.0 / vmax, 0.0
    xd0 = -np.mean(xd[near] * sg[near])
    slope = np.polyfit(xd[near] + xd0 * sg[near], f[near], 1)[0]
    k = max(slope - cb, 0.0) * np.pi / (2.0 * fy)
    return max(f0, 0.0), max(cb, 0.0), fy, np.clip(k, 0.1 / vmax, 1e3 / vmax), xd0


def fit_runs(data: TestData) -> list[dict]:
    """Each run alone with voltage-constant eq. (1) parameters."""
    out = []
    for i in data.runs:
        xd, sg, f, v = data.xd[i], data.sgn_xdd[i], data.force[i], data.v[i]
        names = ("f0.a", "cb", "fy.a", "k.a", "xd0")

        def resid(theta):
            return damper("eq1", _constant_params(theta)).force(xd, sg, v) - f

        sol = _solve(resid, names, _first_guess(xd, sg, f))
        f0, cb, fy, k, xd0 = sol.x
        out.append({"v": float(v.mean()), "f0": f0, "cb": cb, "fy": fy, "k": k, "xd0": xd0})
    return out


def _sigmoid_start(volts, values, d):
    """a, b, c of a/(1 + b exp(-c (V - d))) through the per-run values,
    evaluated by the firmware (f0 alone: cb = fy = 0, xd = 0)."""
    volts, values = np.asarray(volts), np.asarray(values)
    scale = max(np.abs(values).max(), 1e-9)

    def resid(theta):
        a, b, c = theta
        sig = {"a": a, "b": b, "c": c, "d": d}
        return (damper("eq1", {"cb": 0.0, "fy.a": 0.0, "f0": sig}).force(0.0, 0.0, volts)
                - values) / scale

    return _solve(resid, ("a", "b", "c"), (1.1 * scale, 1.0, 0.5)).x


def _g_start(volts, cbs, held):
    """k2, a2, p of g(V) such that cb*g(V) goes through the per-run viscous
    slopes (cb fitted alongside)."""
    volts, cbs = np.asarray(volts), np.asarray(cbs)

    def resid(theta):
        cb, k2, a2, p = theta
        d = damper("eq2", {"g_k2": k2, "g_a2": a2, "g_p": p, "g_i0": held["g_i0"]})
        return (cb * np.array([d.gain(v) for v in volts]) - cbs) / cbs.max()

    return _solve(resid, ("cb",) + G_NAMES, (cbs.min(), 10.0, 0.5, 0.5)).x[1:]


@dataclass
class FitResult:
    model: str
    params: dict            # every firmware damper field (float32 values)
    fitted: tuple           # names fitted
    errors: list            # per run: voltage, rms_N, rms_pct_peak, max_N, peak_N, gain g(V), n
    cost: float
    nfev: int
    seconds: float
    start: str


def evaluate(data: TestData, model: str, params: dict) -> list[dict]:
    """Per-run error of the firmware with these parameters."""
    d = damper(model, params)
    f = d.force(data.xd, data.sgn_xdd, data.v)
    out = []
    for i in data.runs:
        e = f[i] - data.force[i]
        peak = np.abs(data.force[i]).max()
        rms = float(np.sqrt(np.mean(e * e)))
        v = float(data.v[i].mean())
        out.append({"voltage": round(v, 4), "rms_N": rms, "rms_pct_peak": 100.0 * rms / peak,
                    "max_N": float(np.abs(e).max()), "peak_N": float(peak),
                    "gain": d.gain(v), "n": int(i.size)})
    return out


def fit(data: TestData, model: str, per_run: list[dict] | None = None,
        eq1: FitResult | None = None) -> FitResult:
    """Joint fit of one model over every run of `data`; for eq2, `eq1` (an
    eq1 fit of the same data) saves fitting eq. (1) again for its start."""
    t_start = time.perf_counter()
    levels = {round(float(data.v[i].mean()), 2) for i in data.runs}
    if len(levels) < 3:
        raise DataError(f"need runs at 3 or more voltages to fit the sigmoids of V, "
                        f"got {sorted(levels)} V")
    per_run = fit_runs(data) if per_run is None else per_run
    defaults = Damper().params
    held = {"f0.d": defaults["f0"]["d"], "fy.d": defaults["fy"]["d"],
            "k.d": defaults["k"]["d"], "g_i0": defaults["g_i0"]}
    names = EQ1_NAMES + (G_NAMES if model == "eq2" else ())
    weight = np.empty(data.force.size)
    for i in data.runs:
        weight[i] = 1.0 / (np.abs(data.force[i]).max() * np.sqrt(i.size))

    resid = _residual(data, weight, held, model, names)

    volts = [r["v"] for r in per_run]

    def eq1_start(gain):
        x0 = {"cb": np.median([r["cb"] / g for r, g in zip(per_run, gain)]),
              "xd0": np.median([r["xd0"] for r in per_run])}
        for s in SIGMOIDS:
            scaled = [r[s] / (1.0 if s == "k" else g) for r, g in zip(per_run, gain)]
            x0.update(zip((f"{s}.a", f"{s}.b", f"{s}.c"),
                          _sigmoid_start(volts, scaled, held[f"{s}.d"])))
        return [x0[n] for n in EQ1_NAMES]

    starts = {"per-run values": eq1_start([1.0] * len(per_run))}
    if model == "eq2":
        nfev = 0
        if eq1 is None:
            sol = _solve(_residual(data, weight, held, "eq1", EQ1_NAMES), EQ1_NAMES,
                         starts["per-run values"], max_nfev=400)
            x1, nfev = list(sol.x), sol.nfev
        else:
            x1 = [eq1.params[n] for n in EQ1_NAMES]
        # g ~ 1 (p small) with non-zero sensitivities to k2, a2, p.
        starts = {"eq1 fit, g ~ 1": x1 + [10.0, 0.5, 1e-3]}
        k2, a2, p = _g_start(volts, [r["cb"] for r in per_run], held)
        d = damper("eq2", {"g_k2": k2, "g_a2": a2, "g_p": p, "g_i0": held["g_i0"]})
        starts["g(V) from per-run slopes"] = eq1_start([d.gain(v) for v in volts]) + [k2, a2, p]
    else:
        nfev = 0
    best, best_start = None, ""
    for label, x0 in starts.items():
        sol = _solve(resid, names, x0, max_nfev=400)
        nfev += sol.nfev
        if best is None or sol.cost < best.cost:
            best, best_start = sol, label
    flat = _flatten(damper(model, dict(zip(names, map(float, best.x))) | held).params)
    if model == "eq1":
        # g_p = 0 makes g(V) = 1 exactly, so this set also gives eq. (1) when run
        # as the firmware's default model (eq2), e.g. from a damper_params.h.
        flat["g_p"] = 0.0
    return FitResult(model, flat, names, evaluate(data, model, flat), float(best.cost),
                     int(nfev), time.perf_counter() - t_start, best_start)


def _residual(data, weight, held, model, names):
    """Weighted firmware-minus-measured force over the parameters `names`."""
    def resid(theta):
        p = dict(zip(names, map(float, theta))) | held
        return (damper(model, p).force(data.xd, data.sgn_xdd, data.v) - data.force) * weight
    return resid


def _flatten(params: dict, prefix: str = "") -> dict:
    """Nested firmware dict to dotted names, without the model enum."""
    out = {}
    for k, v in params.items():
        if isinstance(v, dict):
            out |= _flatten(v, f"{prefix}{k}.")
        elif k != "model":
            out[f"{prefix}{k}"] = float(v)
    return out
