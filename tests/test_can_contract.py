"""The DBC and the C codec's constants say the same thing (no silent copy)."""
import math

import pytest

from bindings._mrsusp import lib
from can_bridge import contract

DB = contract.load()
C_MESSAGES = range(lib.MRS_CAN_MSG__COUNT)


def msg_of(k):
    return DB.get_message_by_frame_id(lib.mrs_can_msg_id(k))


def test_every_c_message_is_in_the_dbc_and_back():
    c_ids = {lib.mrs_can_msg_id(k) for k in C_MESSAGES}
    assert c_ids == {m.frame_id for m in DB.messages}
    assert len(c_ids) == lib.MRS_CAN_MSG__COUNT
    for m in DB.messages:
        assert lib.mrs_can_msg_id(lib.mrs_can_msg_from_id(m.frame_id)) == m.frame_id


@pytest.mark.parametrize("k", C_MESSAGES)
def test_frame_format_cycle_time_and_e2e_header(k):
    m = msg_of(k)
    assert m.length == lib.MRS_CAN_DLC and not m.is_extended_frame
    family = m.name.split("_")[1]
    cycle = {"Command": lib.MRS_CAN_CYCLE_COMMAND_MS, "Sensor": lib.MRS_CAN_CYCLE_SENSOR_MS,
             "Status": lib.MRS_CAN_CYCLE_STATUS_MS}[family]
    assert m.cycle_time == cycle
    crc, counter = m.get_signal_by_name("CRC"), m.get_signal_by_name("AliveCounter")
    assert (crc.start, crc.length, crc.is_signed) == (0, 8, False)
    assert (counter.start, counter.length, counter.is_signed) == (8, 4, False)
    assert m.dbc.attributes["E2E_Profile"].value == "Profile2"


@pytest.mark.parametrize("k", C_MESSAGES)
def test_data_id_lists_match_the_c(k):
    assert contract.data_ids(msg_of(k)) == [lib.mrs_can_data_id(k, c) for c in range(16)]


def test_data_ids_are_distinct_across_all_messages():
    ids = [i for m in DB.messages for i in contract.data_ids(m)]
    assert len(ids) == len(set(ids)) == 16 * len(DB.messages)


def _is_power_of_two(x):
    return math.frexp(x)[0] == 0.5


SIGNED = [("Sensor", "BodyAcc", lib.MRS_CAN_BODY_ACC_SCALE, "Invalid"),
          ("Sensor", "WheelAcc", lib.MRS_CAN_WHEEL_ACC_SCALE, "Invalid"),
          ("Sensor", "Stroke", lib.MRS_CAN_STROKE_SCALE, "NotAvailable"),
          ("Status", "Fc", lib.MRS_CAN_FORCE_SCALE, "Invalid"),
          ("Status", "FdEst", lib.MRS_CAN_FORCE_SCALE, "Invalid")]


@pytest.mark.parametrize("family,name,scale,code", SIGNED)
def test_signed_signals_match_the_c(family, name, scale, code):
    for m in (m for m in DB.messages if m.name.split("_")[1] == family):
        s = m.get_signal_by_name(name)
        assert s.is_signed and s.length == 16 and s.offset == 0
        assert s.scale == scale and _is_power_of_two(scale)
        assert s.minimum == lib.MRS_CAN_S16_RAW_MIN * scale
        assert s.maximum == lib.MRS_CAN_S16_RAW_MAX * scale
        assert dict(s.choices) == {lib.MRS_CAN_S16_INVALID: code}


def test_voltage_signals_match_the_c():
    m = DB.get_message_by_frame_id(lib.MRS_CAN_ID_COMMAND)
    for corner in contract.CORNERS:
        s = m.get_signal_by_name(f"Voltage_{corner}")
        assert not s.is_signed and s.length == 12 and s.offset == 0
        assert s.scale == lib.MRS_CAN_VOLTAGE_SCALE and _is_power_of_two(s.scale)
        assert s.minimum == lib.MRS_CAN_U12_RAW_MIN * s.scale
        assert s.maximum == lib.MRS_CAN_U12_RAW_MAX * s.scale
        assert dict(s.choices) == {lib.MRS_CAN_U12_INVALID: "Invalid"}
    # The coil's rating must be representable.
    assert m.get_signal_by_name("Voltage_FL").maximum >= lib.MRS_COIL_VOLTAGE_RATING


def test_modes_match_the_c():
    want = {lib.MRS_CAN_MODE_INIT: "Init", lib.MRS_CAN_MODE_ACTIVE: "Active",
            lib.MRS_CAN_MODE_DEGRADED: "Degraded", lib.MRS_CAN_MODE_FAILSAFE: "FailSafe"}
    for m in DB.messages:
        if m.name.split("_")[1] in ("Command", "Status"):
            s = m.get_signal_by_name("Mode")
            assert (s.start, s.length) == (12, 4) and dict(s.choices) == want


def test_ids_per_corner_follow_the_c_bases():
    for i, corner in enumerate(contract.CORNERS):
        assert DB.get_message_by_name(f"MRS_Sensor_{corner}").frame_id == lib.MRS_CAN_ID_SENSOR_BASE + i
        assert DB.get_message_by_name(f"MRS_Status_{corner}").frame_id == lib.MRS_CAN_ID_STATUS_BASE + i
    assert DB.get_message_by_name("MRS_Command").frame_id == lib.MRS_CAN_ID_COMMAND
