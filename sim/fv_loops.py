"""Force-velocity loops under a prescribed sinusoidal stroke x = a sin(w t):
the paper's test (15 mm at 2 Hz, five cycles at 1, 2, 3, 5, 7 V) for the
firmware's algebraic models (eq. 1, eq. 2) and for the Bouc-Wen reference.

Every loop starts from rest at t = 0 and runs `transient + cycles` cycles; the
first `transient` cycles are dropped (the Bouc-Wen states start at zero and
need about one cycle to settle), and the same window is used for the
algebraic models so that all loops share one time grid.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from bindings._mrsusp import lib
from bindings.firmware import Damper
from sim.boucwen import BoucWenParams, prescribed_response

PAPER_VOLTAGES = (1.0, 2.0, 3.0, 5.0, 7.0)
MODELS = {"eq1": lib.MRS_DAMPER_EQ1, "eq2": lib.MRS_DAMPER_EQ2}


@dataclass(frozen=True)
class Stroke:
    """Sinusoidal stroke test: amplitude m, frequency Hz, sampling Hz."""
    amplitude: float = 0.015
    freq: float = 2.0
    cycles: int = 5
    transient: int = 1
    fs: float = 1000.0

    def __call__(self, t):
        w = 2.0 * np.pi * self.freq
        return self.amplitude * np.sin(w * t), self.amplitude * w * np.cos(w * t)

    def samples(self):
        """t, x, xd, xdd over the recorded cycles (after the transient)."""
        n0 = int(round(self.transient * self.fs / self.freq))
        n = int(round(self.cycles * self.fs / self.freq))
        t = np.arange(n0, n0 + n) / self.fs
        w = 2.0 * np.pi * self.freq
        x, xd = self(t)
        return t, x, xd, -w * w * x


@dataclass(frozen=True)
class Loop:
    voltage: float
    t: np.ndarray
    x: np.ndarray
    xd: np.ndarray
    xdd: np.ndarray
    force: np.ndarray


def firmware_loop(voltage: float, model: str = "eq1", stroke: Stroke = Stroke(),
                  damper: Damper | None = None) -> Loop:
    """The firmware's eq. (1)/(2) force; sgn(xdd) = -sgn(sin w t). `damper`
    (a bindings Damper, e.g. with fitted overrides) replaces the defaults."""
    if damper is None:
        damper = Damper(model=MODELS[model])
    t, x, xd, xdd = stroke.samples()
    return Loop(voltage, t, x, xd, xdd, damper.force(xd, np.sign(xdd), voltage).astype(float))


def boucwen_loop(voltage: float, stroke: Stroke = Stroke(),
                 params: BoucWenParams | None = None, preload: bool = False) -> Loop:
    """The Bouc-Wen reference force (implicit solver, tight tolerances)."""
    t, x, xd, xdd = stroke.samples()
    return Loop(voltage, t, x, xd, xdd,
                prescribed_response(stroke, t, voltage, params, preload))


def paper_loops(voltages=PAPER_VOLTAGES, stroke: Stroke = Stroke()) -> dict:
    """{"eq1"|"eq2"|"boucwen": [Loop per voltage]}: the data of Figs. 3-6."""
    out = {name: [firmware_loop(v, name, stroke) for v in voltages] for name in MODELS}
    out["boucwen"] = [boucwen_loop(v, stroke) for v in voltages]
    return out
