"""Is a SocketCAN vcan interface usable here? (stdlib only)

As a module: ``problem(channel)`` is None when ``channel`` can be bound by a
raw CAN socket and is up, else a sentence saying what is missing.
As a script (used by ``make sil-vcan``)::

    python tests/vcan/vcan_probe.py [--create] [CHANNEL]

exits 0 when CHANNEL (default vcan0) is usable, 1 otherwise with the reason
on stderr. ``--create`` first tries ``ip link add dev CHANNEL type vcan`` and
``ip link set up CHANNEL`` when the interface is missing or down (needs root
and a kernel with vcan).
"""

from __future__ import annotations

import errno
import socket
import subprocess
import sys
from pathlib import Path

CAN_RAW = 1
IFF_UP = 0x1


def problem(channel: str = "vcan0") -> str | None:
    af_can = getattr(socket, "AF_CAN", None)
    if af_can is None:
        return "this Python has no socket.AF_CAN (SocketCAN is Linux only)"
    try:
        sock = socket.socket(af_can, socket.SOCK_RAW, CAN_RAW)
    except OSError as exc:
        what = "the kernel has no SocketCAN" if exc.errno == errno.EAFNOSUPPORT else "cannot open a raw CAN socket"
        return f"{what} (AF_CAN socket: {exc.strerror}, errno {exc.errno})"
    with sock:
        try:
            sock.bind((channel,))
        except OSError as exc:
            return (f"no CAN interface {channel} (bind: {exc.strerror}); create one with "
                    f"`ip link add dev {channel} type vcan && ip link set up {channel}`")
    try:
        flags = int(Path(f"/sys/class/net/{channel}/flags").read_text(), 16)
    except (OSError, ValueError):
        flags = IFF_UP  # no sysfs: binding worked, assume it is up
    if not flags & IFF_UP:
        return f"{channel} is down: `ip link set up {channel}`"
    return None


def _ip(*args: str) -> None:
    try:
        subprocess.run(["ip", *args], check=False, stdout=subprocess.DEVNULL,
                       stderr=subprocess.DEVNULL, timeout=10)
    except (OSError, subprocess.SubprocessError):
        pass


def main(argv: list[str]) -> int:
    create = "--create" in argv
    names = [a for a in argv if not a.startswith("-")]
    channel = names[0] if names else "vcan0"
    why = problem(channel)
    if why and create:
        if not Path(f"/sys/class/net/{channel}").exists():
            _ip("link", "add", "dev", channel, "type", "vcan")
        _ip("link", "set", "up", channel)
        why = problem(channel)
    if why:
        print(f"vcan_probe: {channel} not usable: {why}", file=sys.stderr)
        return 1
    print(f"vcan_probe: {channel} usable")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
