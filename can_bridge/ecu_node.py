"""The ECU node: sensor frames in, the C firmware's command and status out.

EcuCore is the node without a bus (frame in, frames out), so the same code
serves a live bus (serve) and a log replay. One firmware instance per
controlled corner. Until the fail-safe mode machine exists, the E2E policy is
the simplest safe one: a frame whose data is not usable (mrs_can_e2e_usable)
steps the firmware with NaN inputs, which commands its fail-safe voltage and
reports mode FailSafe; a repeated frame is stale and ignored (no tick).
"""
from __future__ import annotations

import math
import time
from collections import Counter

import can

from bindings._mrsusp import lib
from bindings.firmware import Ecu
from can_bridge import codec
from can_bridge.bus import operation_error
from can_bridge.transport import command_voltages

STATUS_EVERY = lib.MRS_CAN_CYCLE_STATUS_MS // lib.MRS_CAN_CYCLE_SENSOR_MS
IGNORED = (codec.E2EStatus.WRONG_ID, codec.E2EStatus.REPEATED)


class EcuCore:
    def __init__(self, corners: int = 1, ecu_overrides: dict | None = None,
                 max_delta: int = lib.MRS_CAN_E2E_DEFAULT_MAX_DELTA):
        if not 1 <= corners <= codec.CORNERS:
            raise ValueError(f"corners must be 1..{codec.CORNERS}, got {corners}")
        self.corners = tuple(range(corners))
        self.ecus = {c: Ecu(**(ecu_overrides or {})) for c in self.corners}
        self.rx = {c: codec.Receiver(lib.MRS_CAN_MSG_SENSOR_FL + c, max_delta) for c in self.corners}
        self.command_tx = codec.Sender()
        self.status_tx = {c: codec.Sender() for c in self.corners}
        self.voltage: dict = {}
        self.mode = {c: lib.MRS_CAN_MODE_INIT for c in self.corners}
        self._fresh: set = set()
        self._ticks = Counter()
        self.e2e = Counter()     # E2EStatus name -> count, over sensor frames
        self.lost = 0            # sensor frames missed, from the counters
        self.sent = Counter()    # "command" / "status" -> frames produced

    def handle(self, msg: can.Message) -> list[can.Message]:
        """Frames to send in answer to one received frame (none for most)."""
        corner = codec.msg_index(msg.arbitration_id) - lib.MRS_CAN_MSG_SENSOR_FL
        if corner not in self.corners:
            return []
        status, lost = self.rx[corner].check(msg)
        self.e2e[status.name] += 1
        self.lost += lost
        if status in IGNORED:
            return []
        if codec.usable(status):
            _, s = codec.unpack_sensor(msg)
        else:
            s = codec.SensorValues(math.nan, math.nan, None)
        o = self.ecus[corner].step_raw(s.body_acc, s.wheel_acc, s.stroke)
        self.voltage[corner] = o.voltage
        ok = codec.usable(status) and not (o.flags & lib.MRS_FLAG_INPUT_INVALID)
        self.mode[corner] = lib.MRS_CAN_MODE_ACTIVE if ok else lib.MRS_CAN_MODE_FAILSAFE
        out = []
        self._fresh.add(corner)
        if self._fresh.issuperset(self.corners):  # every corner has its new sample
            self._fresh.clear()
            mode = max(self.mode.values())  # FailSafe (3) > Degraded > Active
            out.append(self.command_tx.protect(codec.pack_command(command_voltages(self.voltage), mode)))
            self.sent["command"] += 1
        self._ticks[corner] += 1
        if self._ticks[corner] % STATUS_EVERY == 0:
            frame = codec.pack_status(corner, self.mode[corner],
                                      o.flags & lib.MRS_CAN_FAULTS_ECU_MASK, o.fc, o.fd_est)
            out.append(self.status_tx[corner].protect(frame))
            self.sent["status"] += 1
        return out

    def stats(self) -> dict:
        return {"sensor_frames": sum(self.e2e.values()), "sensor_frames_lost": self.lost,
                "crc_errors": self.e2e["WRONG_CRC"], "e2e": dict(self.e2e),
                "commands_sent": self.sent["command"], "status_sent": self.sent["status"]}


def serve(bus, core: EcuCore, config: dict, stop=None, duration=None, idle_exit=None,
          logger=None) -> dict:
    """Answer sensor frames until stop is set, duration (s) has passed, or no
    sensor frame came for idle_exit s after the first one."""
    t0 = time.monotonic()
    last = None
    while stop is None or not stop.is_set():
        now = time.monotonic()
        if duration is not None and now - t0 >= duration:
            break
        if idle_exit is not None and last is not None and now - last >= idle_exit:
            break
        try:
            msg = bus.recv(timeout=0.05)
            if msg is None:
                continue
            if logger is not None:
                logger(msg)
            replies = core.handle(msg)
            if replies:
                last = time.monotonic()
            for out in replies:
                out.timestamp, out.is_rx = time.time(), False
                bus.send(out)
                if logger is not None:
                    logger(out)
        except (can.CanOperationError, OSError) as exc:
            raise operation_error(exc, config) from None
    return core.stats()
