"""The machine and the checkout a benchmark ran on, recorded with its figures."""
from __future__ import annotations

import datetime
import os
import platform
import subprocess


def cpu_model() -> str:
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def _git(*args) -> str:
    try:
        return subprocess.run(["git", *args], capture_output=True, text=True,
                              timeout=10).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return ""


def describe() -> dict:
    commit = _git("rev-parse", "--short", "HEAD")
    dirty = bool(_git("status", "--porcelain", "--untracked-files=no"))
    return {
        "machine_cpu": cpu_model(),
        "machine_cores": os.cpu_count(),
        "machine_cores_usable": len(os.sched_getaffinity(0)),
        "machine_python": platform.python_version(),
        "machine_os": f"{platform.system()} {platform.release()} {platform.machine()}",
        "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "git_commit": commit + ("+dirty" if dirty else "") if commit else "unknown",
    }


def load_average() -> float:
    """1-minute load average: how busy the machine was (timings are wall clock)."""
    return os.getloadavg()[0]
