"""What the CAN link does to the signals, without a bus: the DBC's
quantisation through the C codec. `run_semiactive(scenario, CodecTransport())`
is then the reference a lockstep SIL over a real bus must match exactly."""
from __future__ import annotations

import math

from bindings._mrsusp import lib
from can_bridge import codec

# A corner node that gets the Invalid code (or no command) applies this: the
# passive coil-off fail-safe, the firmware's own default.
CORNER_FAILSAFE_V = lib.MRS_ECU_DEFAULT_FAILSAFE_V


def corner_voltage(command: codec.Command, corner: int) -> float:
    """The voltage a corner node applies for a received command."""
    v = command.voltages[corner]
    return CORNER_FAILSAFE_V if math.isnan(v) else v


def command_voltages(corner_volts: dict) -> list:
    """Per-corner list for a command frame: Invalid (NaN) for corners not given."""
    return [corner_volts.get(c, math.nan) for c in range(codec.CORNERS)]


class CodecTransport:
    """Sensors and command through C pack/unpack: the values the other node decodes."""

    def __init__(self, corner: int = 0):
        self.corner = corner

    def sensor(self, s):
        _, v = codec.unpack_sensor(codec.pack_sensor(self.corner, s.body_acc, s.wheel_acc, s.stroke))
        return s._replace(body_acc=v.body_acc, wheel_acc=v.wheel_acc, stroke=v.stroke)

    def command(self, voltage: float) -> float:
        frame = codec.pack_command(command_voltages({self.corner: voltage}))
        return corner_voltage(codec.unpack_command(frame), self.corner)
