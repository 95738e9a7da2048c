"""A python-can peer on a SocketCAN channel, run as a separate process.

    python tests/vcan/vcan_peer.py send CHANNEL COUNT
    python tests/vcan/vcan_peer.py recv CHANNEL COUNT TIMEOUT_S

``send`` sends frames ``expected_frame(0..COUNT-1)`` in order. ``recv`` opens
the bus, prints ``READY`` (so a test starts the sender only once it listens),
receives up to COUNT frames within TIMEOUT_S seconds and prints them as one
JSON line: ``{"frames": [[id, extended, remote, dlc, data_hex], ...]}``.
Both use python-can's ``socketcan`` interface.
"""

from __future__ import annotations

import json
import socket
import sys
import time

import can

SO_RCVBUFFORCE = 33  # Linux; root may exceed net.core.rmem_max


def expected_frame(i: int) -> can.Message:
    """Frame number i: standard and extended IDs alternate, DLC runs 0..8,
    and the first two data bytes (when there are two) hold i."""
    dlc = i % 9
    data = (i & 0xFFFF).to_bytes(2, "big") + bytes((i * 7 + k) & 0xFF for k in range(6))
    if i % 2:
        return can.Message(arbitration_id=(0x1ABC0000 + i) & 0x1FFFFFFF,
                           is_extended_id=True, data=data[:dlc])
    return can.Message(arbitration_id=(0x100 + i) & 0x7FF, is_extended_id=False, data=data[:dlc])


def as_row(msg: can.Message) -> list:
    return [msg.arbitration_id, bool(msg.is_extended_id), bool(msg.is_remote_frame),
            msg.dlc, bytes(msg.data).hex()]


def open_bus(channel: str) -> can.BusABC:
    return can.Bus(interface="socketcan", channel=channel)


def send(channel: str, count: int) -> int:
    with open_bus(channel) as bus:
        for i in range(count):
            bus.send(expected_frame(i), timeout=5.0)
    return 0


def recv(channel: str, count: int, timeout_s: float) -> int:
    with open_bus(channel) as bus:
        sock = getattr(bus, "socket", None)
        if sock is not None:  # room for a whole burst while this process is descheduled
            for opt in (SO_RCVBUFFORCE, socket.SO_RCVBUF):
                try:
                    sock.setsockopt(socket.SOL_SOCKET, opt, 8 << 20)
                    break
                except OSError:
                    continue
        print("READY", flush=True)
        rows: list = []
        deadline = time.monotonic() + timeout_s
        while len(rows) < count:
            left = deadline - time.monotonic()
            if left <= 0:
                break
            msg = bus.recv(timeout=left)
            if msg is not None:
                rows.append(as_row(msg))
    print(json.dumps({"frames": rows}), flush=True)
    return 0


def main(argv: list[str]) -> int:
    if len(argv) >= 3 and argv[0] == "send":
        return send(argv[1], int(argv[2]))
    if len(argv) >= 4 and argv[0] == "recv":
        return recv(argv[1], int(argv[2]), float(argv[3]))
    print(__doc__, file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
