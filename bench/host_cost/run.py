"""Host instructions per control tick: callgrind over the host cost driver.

The driver (bench/host_cost/driver.c, linked against build/host/libmrsusp.a)
steps the golden ticks P and 2P times; the difference of the two instruction
totals, divided by P * ticks, is the cost of one tick with start-up, libc
and the loader cancelled.

    python -m bench.host_cost.run --driver build/host_cost/driver [--passes 1]
"""
from __future__ import annotations

import argparse
import pathlib
import re
import shutil
import subprocess
import sys
import tempfile

_TICKS = re.compile(r"(\d+) passes of (\d+) ticks")


def callgrind_total(driver: pathlib.Path, segment: str, passes: int) -> tuple[int, int]:
    """(instructions executed, ticks per pass) of one driver run under callgrind."""
    if shutil.which("valgrind") is None:
        raise RuntimeError("valgrind not found: apt-get install valgrind")
    with tempfile.TemporaryDirectory() as tmp:
        out = pathlib.Path(tmp) / "callgrind.out"
        proc = subprocess.run(
            ["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}",
             str(driver), segment, str(passes)],
            capture_output=True, text=True, timeout=300)
        if proc.returncode != 0:
            raise RuntimeError(f"{driver} under callgrind failed:\n{proc.stderr[-2000:]}")
        totals = re.search(r"^totals:\s+(\d+)", out.read_text(), re.M)
    ticks = _TICKS.search(proc.stdout)
    if totals is None or ticks is None:
        raise RuntimeError(f"no instruction total or tick count from {driver}")
    return int(totals.group(1)), int(ticks.group(2))


def instructions_per_tick(driver: pathlib.Path, segment: str = "clean", passes: int = 1) -> float:
    one, ticks = callgrind_total(driver, segment, passes)
    two, _ = callgrind_total(driver, segment, 2 * passes)
    return (two - one) / (passes * ticks)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--driver", required=True, type=pathlib.Path)
    ap.add_argument("--passes", type=int, default=1)
    args = ap.parse_args(argv)
    if not args.driver.is_file():
        ap.error(f"{args.driver} not found: run `make fw-cost` (or make {args.driver})")
    try:
        for segment in ("clean", "all"):
            ipt = instructions_per_tick(args.driver, segment, args.passes)
            print(f"host instructions per tick ({segment} ticks): {ipt:.1f}")
    except RuntimeError as err:
        print(f"error: {err}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
