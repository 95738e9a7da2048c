"""Road inputs q(t): ISO 8608 random roads, a haversine bump, a sine sweep.

Each road is a frozen dataclass that records its parameters (`to_dict()` for
results.json, `road_from_dict()` back) and samples itself with
`generate(dt) -> (t, q)`: t = 0, dt, ..., duration, q in metres.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields

import numpy as np

N0 = 0.1
"""ISO 8608 reference spatial frequency n0, cycles/m."""

GQ_N0 = {c: 16e-6 * 4 ** i for i, c in enumerate("ABCDEFGH")}
"""ISO 8608 displacement PSD Gq(n0) at n0 per class (geometric mean of the class), m^3."""

N00 = 0.011
"""Default low cut-off spatial frequency n00, cycles/m (f0 = n00*v): a common
choice, not given by the paper. The road RMS grows as 1/sqrt(n00)."""


def iso8608_psd(n, road_class: str = "C"):
    """One-sided ISO 8608 displacement PSD Gq(n) = Gq(n0)*(n/n0)^-2, m^3 (n in cycles/m)."""
    return GQ_N0[_check_class(road_class)] * (np.asarray(n, dtype=float) / N0) ** -2


def _check_class(road_class):
    if road_class not in GQ_N0:
        raise ValueError(f"road class must be one of {', '.join(GQ_N0)}, got {road_class!r}")
    return road_class


def _positive(owner, **values):
    for name, value in values.items():
        if not (isinstance(value, (int, float)) and not isinstance(value, bool)
                and math.isfinite(value) and value > 0):
            raise ValueError(f"{owner}.{name} must be a finite number > 0, got {value!r}")


def _time(duration, dt):
    _positive("generate", dt=dt)
    n = int(round(duration / dt))
    if n < 1:
        raise ValueError(f"generate: dt = {dt} s is longer than the road's duration {duration} s")
    return np.arange(n + 1) * dt


@dataclass(frozen=True)
class RandomRoad:
    """ISO 8608 class road by filtered white noise, driven at constant speed.

        qd = -2*pi*f0*q + 2*pi*n0*sqrt(Gq(n0)*v)*w(t),   f0 = n00*v

    with w white noise of two-sided PSD 1/2, so that the one-sided PSD of q is
    Gq(n0)*n0^2*v / (f^2 + f0^2) in time, i.e. Gq(n) in space for f >> f0.
    Sampled exactly: q is an Ornstein-Uhlenbeck process, whose samples obey
    q[k+1] = exp(-a*dt)*q[k] + sigma_d*e[k] (a = 2*pi*f0, e ~ N(0, 1)) with
    sigma_d^2 = b^2/2 * (1 - exp(-2*a*dt))/(2*a), b = 2*pi*n0*sqrt(Gq(n0)*v);
    no Euler error and no dt dependence of the PSD. The first sample is drawn
    from the stationary distribution (std b/(2*sqrt(a))) unless start='zero'.
    """

    road_class: str = "C"
    speed: float = 20.0        # m/s
    duration: float = 10.0     # s
    seed: int = 0              # numpy Generator seed: same seed, same road
    n00: float = N00           # cycles/m
    start: str = "stationary"  # or "zero"

    def __post_init__(self):
        _check_class(self.road_class)
        _positive("RandomRoad", speed=self.speed, duration=self.duration, n00=self.n00)
        if not isinstance(self.seed, int) or isinstance(self.seed, bool) or self.seed < 0:
            raise ValueError(f"RandomRoad.seed must be an integer >= 0, got {self.seed!r}")
        if self.start not in ("stationary", "zero"):
            raise ValueError(f"RandomRoad.start must be 'stationary' or 'zero', got {self.start!r}")

    @property
    def f0(self) -> float:
        """Low cut-off frequency n00*v, Hz."""
        return self.n00 * self.speed

    @property
    def rms(self) -> float:
        """Stationary road RMS sqrt(pi*n0^2*Gq(n0)/(2*n00)), m (independent of speed)."""
        return math.sqrt(math.pi * N0 ** 2 * GQ_N0[self.road_class] / (2.0 * self.n00))

    def generate(self, dt: float):
        t = _time(self.duration, dt)
        a = 2.0 * math.pi * self.f0
        b = 2.0 * math.pi * N0 * math.sqrt(GQ_N0[self.road_class] * self.speed)
        phi = math.exp(-a * dt)
        sigma_d = math.sqrt(0.5 * b * b * (1.0 - phi * phi) / (2.0 * a))
        e = np.random.default_rng(self.seed).standard_normal(t.size)
        drive = sigma_d * e
        drive[0] = self.rms * e[0] if self.start == "stationary" else 0.0
        return t, _ar1(phi, drive)

    def to_dict(self) -> dict:
        return {"kind": "random", **asdict(self), "Gq_n0": GQ_N0[self.road_class], "n0": N0,
                "f0_hz": self.f0, "rms_m": self.rms}


@dataclass(frozen=True)
class BumpRoad:
    """Haversine (1 - cos) bump: q = height/2*(1 - cos(2*pi*s/length)) over 0 <= s <= length,
    s = speed*(t - t_start) the distance travelled on the bump; flat before and after."""

    height: float = 0.05   # m
    length: float = 1.0    # m
    speed: float = 10.0    # m/s
    t_start: float = 0.5   # s
    duration: float = 3.0  # s

    def __post_init__(self):
        _positive("BumpRoad", height=self.height, length=self.length, speed=self.speed,
                  duration=self.duration)
        if not (math.isfinite(self.t_start) and 0 <= self.t_start < self.duration):
            raise ValueError(f"BumpRoad.t_start must be in [0, duration), got {self.t_start!r}")

    def generate(self, dt: float):
        t = _time(self.duration, dt)
        s = self.speed * (t - self.t_start)
        on = (s >= 0.0) & (s <= self.length)
        q = np.where(on, 0.5 * self.height * (1.0 - np.cos(2.0 * np.pi * s / self.length)), 0.0)
        return t, q

    def to_dict(self) -> dict:
        return {"kind": "bump", **asdict(self)}


@dataclass(frozen=True)
class SineSweep:
    """q = amplitude*sin(phase(t)), frequency from f_start to f_end over duration.

    'linear': f(t) = f_start + (f_end - f_start)*t/T;
    'log':    f(t) = f_start*(f_end/f_start)^(t/T) (equal time per octave).
    """

    amplitude: float = 0.01  # m
    f_start: float = 0.5     # Hz
    f_end: float = 20.0      # Hz
    duration: float = 20.0   # s
    spacing: str = "log"     # or "linear"

    def __post_init__(self):
        _positive("SineSweep", amplitude=self.amplitude, f_start=self.f_start,
                  f_end=self.f_end, duration=self.duration)
        if self.spacing not in ("log", "linear"):
            raise ValueError(f"SineSweep.spacing must be 'log' or 'linear', got {self.spacing!r}")
        if self.spacing == "log" and self.f_start == self.f_end:
            raise ValueError("SineSweep: a log sweep needs f_start != f_end (use 'linear' for a sine)")

    def frequency(self, t):
        """Instantaneous frequency at t, Hz."""
        r = np.asarray(t, dtype=float) / self.duration
        if self.spacing == "linear":
            return self.f_start + (self.f_end - self.f_start) * r
        return self.f_start * (self.f_end / self.f_start) ** r

    def generate(self, dt: float):
        t = _time(self.duration, dt)
        T, f1, f2 = self.duration, self.f_start, self.f_end
        if self.spacing == "linear":
            cycles = f1 * t + 0.5 * (f2 - f1) * t * t / T
        else:
            k = math.log(f2 / f1) / T
            cycles = f1 * np.expm1(k * t) / k
        return t, self.amplitude * np.sin(2.0 * np.pi * cycles)

    def to_dict(self) -> dict:
        return {"kind": "sweep", **asdict(self)}


def _ar1(phi: float, drive: np.ndarray) -> np.ndarray:
    """q[k] = phi*q[k-1] + drive[k], q[-1] = 0 (scipy's lfilter([1], [1, -phi]),
    written out so that the CAN nodes need no scipy at start-up)."""
    q = np.empty_like(drive)
    acc = 0.0
    for k, d in enumerate(drive.tolist()):
        acc = phi * acc + d
        q[k] = acc
    return q


ROAD_KINDS = {"random": RandomRoad, "bump": BumpRoad, "sweep": SineSweep}


def road_from_dict(d: dict):
    """Rebuild a road from its to_dict() record (derived entries are ignored)."""
    kind = d.get("kind")
    if kind not in ROAD_KINDS:
        raise ValueError(f"road kind must be one of {', '.join(ROAD_KINDS)}, got {kind!r}")
    cls = ROAD_KINDS[kind]
    return cls(**{f.name: d[f.name] for f in fields(cls) if f.name in d})
