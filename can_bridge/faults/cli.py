"""`python -m can_bridge faults`: run the fault catalogue, print the
scoreboard, write it as JSON. Exit status 1 if any fault was not handled as
specified (so CI can gate on it)."""
from __future__ import annotations

import json
import pathlib
import sys


def add_parser(sub) -> None:
    p = sub.add_parser("faults", help="inject bus faults between plant and ECU; scoreboard")
    p.add_argument("--json", type=pathlib.Path, help="write the scoreboard here")
    p.add_argument("--kinds", help="comma-separated fault kinds (default: all)")
    p.add_argument("--seed", type=int, default=0, help="road and jitter seed (default 0)")


def run(a) -> int:
    from can_bridge.faults import scoreboard
    wanted = [k.strip() for k in a.kinds.split(",") if k.strip()] if a.kinds else None
    board = scoreboard.run(wanted, a.seed)
    print(scoreboard.format_table(board))
    if a.json is not None:
        try:
            a.json.write_text(json.dumps(board, indent=2) + "\n")
        except OSError as exc:
            print(f"error: cannot write {a.json}: {exc.strerror}", file=sys.stderr)
            return 2
    return 0 if board["all_handled"] else 1
