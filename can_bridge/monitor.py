"""Print the frames on the bus, decoded with the DBC, with their E2E status."""
from __future__ import annotations

import time

import can
from cantools.autosar.end_to_end import check_profile2_crc

from can_bridge import codec, contract
from can_bridge.bus import operation_error


class Decoder:
    """DBC decoding plus the C E2E check, one receiver per message."""

    def __init__(self, db):
        self.db = db
        self.rx = {}

    def line(self, msg: can.Message) -> str:
        head = f"{msg.timestamp:17.6f} {msg.arbitration_id:03X} [{msg.dlc}] {bytes(msg.data).hex(' ')}"
        try:
            m = self.db.get_message_by_frame_id(msg.arbitration_id)
        except KeyError:
            return head + "  (not in the DBC)"
        k = codec.msg_index(msg.arbitration_id)
        rx = self.rx.setdefault(k, codec.Receiver(k))
        status, lost = rx.check(msg)
        e2e = status.name + (f"({lost} lost)" if lost else "")
        try:
            values = m.decode(bytes(msg.data), decode_choices=True)
        except Exception as exc:  # wrong length and the like: show, don't stop
            return f"{head}  {m.name} undecodable: {exc}  E2E {e2e}"
        if len(msg.data) == m.length and not check_profile2_crc(bytes(msg.data),
                                                                 contract.data_id(m, bytes(msg.data))):
            e2e += " (cantools: CRC bad)"
        shown = " ".join(f"{name}={_fmt(v)}" for name, v in values.items()
                         if name not in ("CRC", "AliveCounter"))
        return f"{head}  {m.name} {shown}  E2E {e2e}"


def _fmt(v):
    return f"{v:.6g}" if isinstance(v, float) else str(v)


def run(bus, db, config: dict, count=None, duration=None, out=print, logger=None) -> int:
    dec = Decoder(db)
    n = 0
    t_end = None if duration is None else time.monotonic() + duration
    try:
        while (count is None or n < count) and (t_end is None or time.monotonic() < t_end):
            msg = bus.recv(timeout=0.1)
            if msg is None:
                continue
            if logger is not None:
                logger(msg)
            out(dec.line(msg))
            n += 1
    except (can.CanOperationError, OSError) as exc:
        raise operation_error(exc, config) from None
    return n
