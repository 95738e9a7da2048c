"""`python -m sim sweep [--classes A,B,C,D] [--speeds 10,20,30] [--modes ...]
[--duration S] [--seed N] [--plant algebraic|boucwen] [--out FILE.json|csv]
[--jobs N]`: closed-loop runs over road class, speed and mode through the C
fast path, with a progress line on stderr; writes the metrics table and
prints a summary (Wk-weighted RMS body acceleration per mode).
"""
from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

from sim.closed_loop import MODES
from sim.roads import GQ_N0
from sim.scenario import PLANT_DAMPERS, Scenario
from sim.sweep import Grid, run_grid, write


class UsageError(ValueError):
    pass


def _list(text: str, what: str) -> list:
    items = [t.strip() for t in text.split(",") if t.strip()]
    if not items:
        raise UsageError(f"--{what} needs a comma-separated list, got '{text}'")
    return items


def _classes(text: str) -> tuple:
    out = tuple(c.upper() for c in _list(text, "classes"))
    bad = [c for c in out if c not in GQ_N0]
    if bad:
        raise UsageError(f"unknown road class {', '.join(bad)}; ISO 8608 classes: {', '.join(GQ_N0)}")
    return out


def _speeds(text: str) -> tuple:
    out = []
    for s in _list(text, "speeds"):
        try:
            v = float(s)
        except ValueError:
            raise UsageError(f"speed '{s}' is not a number (m/s)") from None
        if not (0.0 < v < 1e3):  # also refuses nan and inf
            raise UsageError(f"speed {s} m/s must be in (0, 1000)")
        out.append(v)
    return tuple(out)


def _modes(text: str) -> tuple:
    out = tuple(_list(text, "modes"))
    bad = [m for m in out if m not in MODES]
    if bad:
        raise UsageError(f"unknown mode {', '.join(bad)}; modes: {', '.join(MODES)}")
    return out


def _out_path(text: str | None) -> Path | None:
    """Checked before any run, so a bad path does not waste the sweep."""
    if text is None:
        return None
    path = Path(text)
    if path.suffix not in (".json", ".csv"):
        raise UsageError(f"--out {text}: give a .json or .csv file")
    folder = path.parent if str(path.parent) else Path(".")
    if path.is_dir() or not folder.is_dir() or not os.access(folder, os.W_OK) \
            or (path.exists() and not os.access(path, os.W_OK)):
        raise UsageError(f"--out {text}: cannot write there")
    return path


def parse_args(argv):
    ap = argparse.ArgumentParser(prog="python -m sim sweep", description=__doc__.splitlines()[0])
    ap.add_argument("--classes", default="A,B,C,D", help="ISO 8608 road classes (default A,B,C,D)")
    ap.add_argument("--speeds", default="10,20,30", help="speeds in m/s (default 10,20,30)")
    ap.add_argument("--modes", default=",".join(MODES), help=f"default: all ({','.join(MODES)})")
    ap.add_argument("--duration", type=float, default=10.0, help="s per run (default 10)")
    ap.add_argument("--seed", type=int, default=0, help="road seed of every point (default 0)")
    ap.add_argument("--plant", choices=PLANT_DAMPERS, default="algebraic",
                    help="the MR damper the car has (default algebraic)")
    ap.add_argument("--out", help="write the table to FILE.json or FILE.csv")
    ap.add_argument("--jobs", type=int, default=1, help="runs in parallel (default 1)")
    return ap.parse_args(argv)


class ProgressLine:
    """`done/total` with the point just finished and the time left, on stderr:
    rewritten in place on a terminal, one line per tenth of the grid otherwise."""

    def __init__(self, stream=None):
        self.stream = stream if stream is not None else sys.stderr
        self.t0 = time.perf_counter()
        self.tty = self.stream.isatty()
        self._shown = 0

    def __call__(self, done: int, total: int, point: tuple) -> None:
        elapsed = time.perf_counter() - self.t0
        left = elapsed / done * (total - done)
        c, v, m = point
        text = f"sweep {done:>4}/{total} ({100 * done // total:3d}%)  {c} {v:g} m/s {m:<11}" \
               f" {elapsed:6.1f} s, ~{left:.0f} s left"
        if self.tty:
            self.stream.write("\r" + text + ("\n" if done == total else ""))
        elif done == total or 10 * done // total > self._shown:
            self._shown = 10 * done // total
            self.stream.write(text + "\n")
        self.stream.flush()


def summary(grid: Grid, rows: list) -> str:
    """Wk RMS body acceleration per (class, speed) and mode; % change against
    passive when passive is in the grid."""
    by = {(r["road_class"], r["speed"], r["mode"]): r for r in rows}
    has_passive = "passive" in grid.modes
    lines = ["Wk-weighted RMS body acceleration, m/s^2"
             + (" (% against passive)" if has_passive else ""),
             "class  speed " + "".join(f"{m:>18}" for m in grid.modes)]
    for c in grid.classes:
        for v in grid.speeds:
            cells = []
            for m in grid.modes:
                a = by[(c, v, m)]["rms_body_accel_wk"]
                if has_passive and m != "passive":
                    p = by[(c, v, "passive")]["rms_body_accel_wk"]
                    cells.append(f"{a:9.3f} ({100 * (a / p - 1):+5.1f}%)")
                else:
                    cells.append(f"{a:9.3f}        ")
            lines.append(f"{c:>5} {v:6g} " + "".join(f"{x:>18}" for x in cells))
    return "\n".join(lines)


def run(args) -> int:
    grid = Grid(classes=_classes(args.classes), speeds=_speeds(args.speeds),
                modes=_modes(args.modes), duration=args.duration, seed=args.seed,
                base=Scenario(plant_damper=args.plant))
    if args.jobs < 1:
        raise UsageError(f"--jobs {args.jobs}: need at least 1")
    out = _out_path(args.out)
    t0 = time.perf_counter()
    rows = run_grid(grid, args.jobs, ProgressLine())
    wall = time.perf_counter() - t0
    if out is not None:
        write(out, grid, rows)
    print(summary(grid, rows))
    print(f"\n{len(rows)} runs of {grid.duration:g} s in {wall:.1f} s"
          + (f"; table written to {out}" if out else ""))
    return 0


def main(argv) -> int:
    """argv[0] is the command name ("sweep")."""
    try:
        args = parse_args(argv[1:])
    except SystemExit as exc:  # argparse has printed the usage or the error
        return int(exc.code or 0)
    try:
        return run(args)
    except ValueError as exc:  # UsageError, and the grid's and scenario's own checks
        print(f"sim sweep: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:
        print(f"sim sweep: {exc.filename or ''}: {exc.strerror}", file=sys.stderr)
        return 1
