"""A supervisor with a sensor node in front of it, for the fail-safe tests:
frames are built with the C codec (from the DBC layout), edited by signal
name, and every tick's output is kept."""
from __future__ import annotations

import math

import numpy as np

from bindings._mrsusp import lib
from bindings.supervisor import Supervisor
from can_bridge import codec
from can_bridge.faults.kinds import edit


def wave(k: int) -> tuple:
    """Body and wheel accelerations of tick k (gravity included): two sines
    the law reacts to, up to Vmax."""
    t = k * 1e-3
    return 9.81 + 3.0 * math.sin(9.0 * t), 9.81 + 20.0 * math.sin(70.0 * t)


class Rig:
    def __init__(self, corner: int = 0, ecu: dict | None = None, **overrides):
        self.sup = Supervisor(corner, ecu, **overrides)
        self.corner = corner
        self.tx = codec.Sender()
        self.k = 0
        self.outs: list = []   # (mode, voltage, faults, detected, ramping, ecu voltage or None)

    def frame(self, body=None, wheel=None, stroke=None):
        """This tick's sensor frame: the wave unless values are given."""
        b, w = wave(self.k)
        body, wheel = (b if body is None else body), (w if wheel is None else wheel)
        return self.tx.protect(codec.pack_sensor(self.corner, body, wheel, stroke))

    def send(self, msg) -> int:
        return self.sup.rx(msg)[0]

    def tick(self, *frames):
        for f in frames:
            self.send(f)
        o = self.sup.tick()
        self.outs.append((o.mode, o.voltage, o.faults, o.detected, o.ramping,
                          o.ecu.voltage if o.stepped else None))
        self.k += 1
        return o

    def good(self, n: int = 1, **signals):
        """n ticks, each with a fresh sensor frame (signals edited if given)."""
        o = None
        for _ in range(n):
            f = self.frame()
            o = self.tick(edit(f, **signals) if signals else f)
        return o

    def until_voltage(self, at_least: float, limit: int = 5000):
        """Good ticks until the command is at least `at_least` V."""
        for _ in range(limit):
            if self.good().voltage >= at_least:
                return self.outs[-1][1]
        raise AssertionError(f"the law never commanded {at_least} V in {limit} ticks")

    @property
    def voltages(self) -> np.ndarray:
        return np.array([o[1] for o in self.outs])

    @property
    def modes(self) -> list:
        return [o[0] for o in self.outs]


MODE = {"INIT": lib.MRS_CAN_MODE_INIT, "ACTIVE": lib.MRS_CAN_MODE_ACTIVE,
        "DEGRADED": lib.MRS_CAN_MODE_DEGRADED, "FAILSAFE": lib.MRS_CAN_MODE_FAILSAFE}
