"""Ride and road-holding metrics of a quarter-car run.

Input: a mapping of equal-length arrays sampled every dt, with at least
`z2dd` (body acceleration, m/s^2), `x` (stroke, m), `tyre_load` (dynamic tyre
load k1*(z1 - q), N) and `static_load` (N, scalar or array), e.g. the dict
returned by `sim.quarter_car.QuarterCar.run()`.
"""
from __future__ import annotations

import math

import numpy as np

from sim import iso2631

METRIC_KEYS = ("rms_body_accel", "rms_body_accel_wk", "rms_susp_defl", "peak_susp_defl",
               "rms_tyre_load", "rms_tyre_load_ratio", "tyre_liftoff_fraction")

NPERSEG = 4096
"""Welch segment length: 4.1 s at 1 kHz, 0.24 Hz resolution, enough to resolve
the ~1.2 Hz body mode; Hann window, 50% overlap (scipy's defaults)."""


def _rms(a) -> float:
    return float(np.sqrt(np.mean(np.square(a))))


def _column(run, key, n=None):
    if key not in run:
        raise ValueError(f"metrics: the run has no '{key}' signal (has: {', '.join(sorted(run))})")
    a = np.asarray(run[key], dtype=float)
    if n is not None and a.ndim and a.shape != (n,):
        raise ValueError(f"metrics: '{key}' has shape {a.shape}, expected ({n},)")
    return a


def _start(n: int, dt: float, discard: float) -> int:
    """Index of the first sample kept after `discard` seconds."""
    if not (math.isfinite(dt) and dt > 0):
        raise ValueError(f"metrics: dt must be a finite number > 0 s, got {dt!r}")
    i0 = int(round(discard / dt)) if discard else 0
    if not (0 <= i0 < n - 1):
        raise ValueError(f"metrics: discard = {discard} s leaves no samples of a {n * dt:g} s run")
    return i0


def rms_body_accel(run, dt: float, discard: float = 0.0) -> float:
    """RMS body acceleration alone: the value ride_metrics reports, without
    the Wk filter (and so without scipy, for the CAN plant node)."""
    acc = _column(run, "z2dd")
    return _rms(acc[_start(acc.size, dt, discard):])


def ride_metrics(run, dt: float, discard: float = 0.0) -> dict:
    """The metrics of a run, skipping its first `discard` seconds.

    The Wk filter runs over the whole record before the cut, so its own start
    transient (the 0.4 Hz high pass settles in ~1 s) falls in the discarded part.
    tyre_liftoff_fraction is the share of samples where the dynamic tyre load
    exceeds the static load, i.e. where a real tyre would leave the road (the
    linear tyre model keeps pulling instead: results there are not physical).
    """
    if not (math.isfinite(dt) and dt > 0):
        raise ValueError(f"metrics: dt must be a finite number > 0 s, got {dt!r}")
    acc = _column(run, "z2dd")
    if acc.ndim != 1:
        raise ValueError("metrics: 'z2dd' must be a 1-D array")
    n = acc.size
    x = _column(run, "x", n)
    tyre = _column(run, "tyre_load", n)
    static = _column(run, "static_load", n)
    i0 = _start(n, dt, discard)
    acc_wk = iso2631.weight(acc, 1.0 / dt)
    static_load = float(np.mean(static[i0:] if static.ndim else static))
    rms_tyre = _rms(tyre[i0:])
    return {
        "rms_body_accel": rms_body_accel(run, dt, discard),
        "rms_body_accel_wk": _rms(acc_wk[i0:]),
        "rms_susp_defl": _rms(x[i0:]),
        "peak_susp_defl": float(np.max(np.abs(x[i0:]))),
        "rms_tyre_load": rms_tyre,
        "rms_tyre_load_ratio": rms_tyre / static_load,
        "tyre_liftoff_fraction": float(np.mean(tyre[i0:] > static_load)),
    }


def body_accel_psd(run_or_acc, dt: float, discard: float = 0.0, nperseg: int = NPERSEG):
    """Welch one-sided PSD of body acceleration: (f in Hz, PSD in (m/s^2)^2/Hz).

    nperseg is cut to the record length if the record is shorter.
    """
    acc = _column(run_or_acc, "z2dd") if isinstance(run_or_acc, dict) else np.asarray(run_or_acc, float)
    i0 = int(round(discard / dt)) if discard else 0
    acc = acc[i0:]
    if acc.size < 16:
        raise ValueError(f"body_accel_psd: only {acc.size} samples after the discard")
    from scipy import signal  # imported on use: see sim/iso2631.py

    return signal.welch(acc, fs=1.0 / dt, nperseg=min(nperseg, acc.size))
