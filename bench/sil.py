"""Software-in-the-loop over python-can's `virtual` interface: the ECU node
(a thread) and the plant node, each on its own bus, one frame per message.

Runs can_bridge.sil.run, the function behind
    python -m can_bridge sil --interface virtual --pacing P --duration N
in this process, so that a frame hook can time the bus run alone: the CLI
reports no wall time, and its process time would include the imports and
the in-process comparison run that follows the bus run.
  lockstep  steps per second: the plant waits for each command, so this is
            the round-trip throughput of the two Python nodes
  realtime  1 kHz by the wall clock: latency from sensor frame sent to
            command received (p50/p99/max) and ticks whose command missed
            its deadline
"""
from __future__ import annotations

import time

from can_bridge import sil
from can_bridge.bus import resolve_config


class _FrameClock:
    """Frame hook (the ECU node's logger): the times of its first and last frame."""

    def __init__(self):
        self.first = self.last = None
        self.frames = 0

    def __call__(self, _msg) -> None:
        now = time.perf_counter()
        if self.first is None:
            self.first = now
        self.last = now
        self.frames += 1


def _run(pacing: str, duration: float, clock=None) -> dict:
    config = resolve_config("virtual")
    return sil.run(config, sil.scenario_for(duration, seed=0), pacing, logger=clock)


def lockstep(duration: float = 10.0) -> dict:
    clock = _FrameClock()
    out = _run("lockstep", duration, clock)
    if out["steps"] < 2 or clock.frames < 2:
        raise RuntimeError(f"lockstep SIL ran {out['steps']} steps, {clock.frames} frames")
    return {
        "sil_lockstep_steps": out["steps"],
        "sil_lockstep_steps_per_s": (out["steps"] - 1) / (clock.last - clock.first),
        "sil_lockstep_frames_lost": out["frames_lost"],
        "sil_lockstep_max_abs_voltage_diff_vs_inprocess": out["max_abs_voltage_diff_vs_inprocess"],
    }


def realtime(duration: float = 60.0) -> dict:
    out = _run("realtime", duration)
    missing = [k for k in ("latency_p50_us", "latency_p99_us", "latency_max_us",
                           "deadline_misses") if k not in out]
    if missing or out["latency_p99_us"] is None:
        raise RuntimeError(f"realtime SIL reported no {', '.join(missing) or 'command in time'}")
    return {
        "sil_rt_steps": out["steps"],
        "sil_rt_latency_p50_us": out["latency_p50_us"],
        "sil_rt_latency_p99_us": out["latency_p99_us"],
        "sil_rt_latency_max_us": out["latency_max_us"],
        "sil_rt_deadline_misses": out["deadline_misses"],
        "sil_rt_frames_lost": out["frames_lost"],
    }
