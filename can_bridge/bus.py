"""Opening a python-can bus with python-can's own configuration, and turning
the errors users hit into one clear line each (raised as BusError).

Configuration is can.util.load_config's: command-line values first, then
can.rc, the CAN_INTERFACE / CAN_CHANNEL / CAN_BITRATE environment variables,
then the config files (~/.canrc, can.ini, ...). If none of them names an
interface, the demo's default `virtual` is used.
"""
from __future__ import annotations

import errno

import can

DEFAULT_INTERFACE = "virtual"
VCAN_HELP = ("create it with:\n  sudo modprobe vcan\n  sudo ip link add dev {ch} type vcan\n"
             "  sudo ip link set up {ch}")


class BusError(Exception):
    """A bus could not be opened or used; the message says what to do."""

    exit_code = 3


class BusOperationError(BusError):
    exit_code = 4


def _named_interface(given: dict):
    """The interface the configuration sources name, or None (same order as load_config)."""
    sources = [given, can.rc, can.util.load_environment_config(), can.util.load_file_config()]
    for cfg in sources:
        value = cfg.get("interface") or cfg.get("bustype")
        if value:
            return value
    return None


def resolve_config(interface=None, channel=None, bitrate=None) -> dict:
    given = {k: v for k, v in (("interface", interface), ("channel", channel),
                                ("bitrate", bitrate)) if v is not None}
    if _named_interface(given) is None:
        given["interface"] = DEFAULT_INTERFACE
    try:
        return dict(can.util.load_config(config=given))
    except can.CanInterfaceNotImplementedError:
        name = _named_interface(given)
        known = ", ".join(sorted(can.VALID_INTERFACES))
        raise BusError(f"unknown CAN interface {name!r}; python-can knows: {known}") from None
    except ValueError as exc:
        raise BusError(f"bad CAN configuration: {exc}") from None


def _os_error(exc: OSError, interface, channel) -> BusError:
    where = f"{interface} channel {channel!r}"
    if exc.errno == errno.ENODEV:
        return BusError(f"CAN channel {channel!r} does not exist ({where}); "
                        + VCAN_HELP.format(ch=channel or "vcan0"))
    if exc.errno in (errno.EPERM, errno.EACCES):
        return BusError(f"permission denied opening {where}: run as a user allowed to use "
                        "the device (or sudo), or check the interface's udev rules")
    if exc.errno == errno.EAFNOSUPPORT:
        return BusError(f"this kernel has no SocketCAN support, so {where} cannot be opened; "
                        "use --interface virtual here, or a kernel with CAN where you can "
                        + VCAN_HELP.format(ch=channel or "vcan0"))
    if exc.errno == errno.ENETDOWN:
        return BusError(f"{where} is down; bring it up: sudo ip link set up {channel}")
    return BusError(f"cannot open {where}: {exc.strerror or exc}")


def open_bus(config: dict, **extra) -> can.BusABC:
    interface, channel = config.get("interface"), config.get("channel")
    if channel is None and interface not in ("virtual",):
        raise BusError(f"no CAN channel given for interface {interface!r}: "
                       "pass --channel (e.g. vcan0, can0) or set CAN_CHANNEL")
    try:
        return can.Bus(**config, **extra)
    except OSError as exc:
        raise _os_error(exc, interface, channel) from None
    except can.CanInitializationError as exc:
        cause = exc.__cause__ or exc.__context__
        if isinstance(cause, OSError):
            raise _os_error(cause, interface, channel) from None
        raise BusError(f"cannot open {interface} channel {channel!r}: {exc}") from None
    except (can.CanInterfaceNotImplementedError, ImportError) as exc:
        raise BusError(f"CAN interface {interface!r} is not usable here: {exc}") from None
    except can.CanError as exc:
        raise BusError(f"cannot open {interface} channel {channel!r}: {exc}") from None


def operation_error(exc: Exception, config: dict) -> BusOperationError:
    """A send/receive failure (bus-off, error passive, adapter gone...)."""
    where = f"{config.get('interface')} channel {config.get('channel')!r}"
    hint = ("the controller may be bus-off: check wiring, termination (120 ohm at each end) "
            "and that every node uses the same bitrate")
    if isinstance(exc, OSError) and exc.errno == errno.ENOBUFS:
        hint = "the transmit queue is full: no node acknowledges the frames (alone on the bus?)"
    return BusOperationError(f"CAN bus error on {where}: {exc}; {hint}")
