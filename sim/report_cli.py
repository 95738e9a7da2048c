"""`python -m sim paper --out DIR` and `python -m sim demo`."""
from __future__ import annotations

import argparse
import pathlib
import sys

from sim.report import StudyConfig, write

DEMO_OUT = pathlib.Path("out/paper")


def parser(name: str) -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog=f"python -m sim {name}",
                                 description="Reproduce the paper's passive/active/semi-active "
                                             "study with the firmware in the loop.")
    ap.add_argument("--out", type=pathlib.Path, default=DEMO_OUT if name == "demo" else None,
                    required=name != "demo", help="output folder (created)")
    ap.add_argument("--seed", type=int, default=StudyConfig.seed, help="road seed")
    ap.add_argument("--duration", type=float, default=StudyConfig.duration, help="road length, s")
    ap.add_argument("--road-class", default=StudyConfig.road_class, help="ISO 8608 class A-H")
    ap.add_argument("--speed", type=float, default=StudyConfig.speed, help="m/s")
    return ap


def main(argv) -> int:
    name, rest = argv[0], argv[1:]
    args = parser(name).parse_args(rest)
    try:
        cfg = StudyConfig(seed=args.seed, duration=args.duration, road_class=args.road_class,
                          speed=args.speed)
        if args.out.exists() and not args.out.is_dir():
            raise ValueError(f"--out {args.out} exists and is not a folder")
        res = write(args.out, cfg)
    except (ValueError, OSError) as e:
        print(f"sim {name}: {e}", file=sys.stderr)
        return 2
    print(f"\nwrote {args.out}/results.json, {args.out}/report.md and {len(res['figures'])} figures "
          f"in {res['elapsed_s']:.0f} s")
    for row in res["claims"]:
        print(f"  {row['metric']}: passive {row['passive']:.3f}  active {row['active']:.3f}  "
              f"semi-active {row['semi_active']:.3f}  (semi achieves "
              f"{row['semi_share_of_active_gain']:.0%} of active's gain)")
    return 0
