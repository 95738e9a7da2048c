"""The DBC contract: loading it with a clear error, and what it says about E2E.

The DBC (suspension.dbc next to this file) is the source of truth for frame
layout, scales, cycle times and the E2E Data IDs; the C codec restates them
and tests/test_can_contract.py checks that both agree.
"""
from __future__ import annotations

import pathlib


DEFAULT_DBC = pathlib.Path(__file__).with_name("suspension.dbc")
CORNERS = ("FL", "FR", "RL", "RR")


class ContractError(Exception):
    """The DBC cannot be used: missing, unparsable, or not our contract."""


def load(path=None):
    """The DBC as a cantools Database (cantools is imported here: the ECU and
    plant nodes never need it, and it costs seconds at start-up in the
    emulated vcan guest)."""
    import cantools

    path = pathlib.Path(path) if path is not None else DEFAULT_DBC
    try:
        return cantools.database.load_file(str(path), database_format="dbc")
    except FileNotFoundError:
        raise ContractError(f"DBC file not found: {path}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ContractError(f"cannot read DBC file {path}: {exc}") from None
    except Exception as exc:  # cantools raises its own ParseError and friends
        raise ContractError(f"bad DBC file {path}: {exc}") from None


def data_ids(message) -> list[int]:
    """The message's E2E profile 2 DataIDList (16 entries, indexed by counter)."""
    attr = message.dbc.attributes.get("E2E_DataIDList") if message.dbc else None
    if attr is None or not str(attr.value).strip():
        raise ContractError(f"message {message.name} has no E2E_DataIDList attribute")
    try:
        ids = [int(x, 0) for x in str(attr.value).split(",")]
    except ValueError:
        raise ContractError(f"message {message.name}: E2E_DataIDList {attr.value!r} "
                            "is not a comma-separated list of integers") from None
    if len(ids) != 16 or not all(0 <= i <= 0xFF for i in ids):
        raise ContractError(f"message {message.name}: E2E_DataIDList needs 16 bytes, got {ids}")
    return ids


def data_id(message, payload: bytes) -> int:
    """The Data ID that protects this payload: the list entry of its counter."""
    return data_ids(message)[payload[1] & 0x0F]
