"""The SIL on a real vcan0: `python -m can_bridge ecu` and `... plant` as
separate processes on python-can's socketcan interface, with can-utils'
candump and cansend as independent peers.

Duration of the lockstep run: 2 s of simulated time (2000 ticks, 4200
frames). It must exceed the scenario's 1 s of discarded start-up transient,
and 2000 ticks through two emulated Python processes stay well inside the
guest's time budget, while the road has long since excited the damper (the
in-process reference spans more than 0.5 V, so the comparison is not between
two idle runs).
"""

from __future__ import annotations

import hashlib
import math
import signal
import subprocess
from collections import Counter

import can
import numpy as np
import pytest

from bindings._mrsusp import lib
from can_bridge import sil
from can_bridge.ecu_node import STATUS_EVERY
from can_bridge.transport import CodecTransport
from sim.closed_loop import run_semiactive
from sil_helpers import (COMMAND, SENSOR_FL, STATUS_FL, bound, cansend_arg, decode, e2e_ok,
                         ecu_node, finish, read_json, run_plant, sensor_frame)
from test_vcan_can_utils import parse_candump_log

DURATION, SEED = 2.0, 11
STEPS = int(DURATION * 1000)
PLANT_TIMEOUT = 150.0  # s: generous for the emulator; a hung node fails, never blocks CI


@pytest.fixture(scope="module")
def lockstep(vcan_channel, can_utils, tmp_path_factory):
    """One lockstep run over vcan0 with candump recording the whole bus."""
    tmp = tmp_path_factory.mktemp("lockstep")
    log = tmp / "candump.log"
    with open(log, "w") as dump_out, \
         bound([can_utils["candump"], "-L", vcan_channel], vcan_channel,
               stdout=dump_out, stderr=subprocess.PIPE, text=True) as dump, \
         ecu_node(vcan_channel, tmp / "ecu.json") as ecu:
        plant = run_plant(vcan_channel, DURATION, SEED, tmp / "plant.json", timeout=PLANT_TIMEOUT)
        rc, err = finish(ecu, timeout=30)
        assert rc == 0, f"ecu exited with {rc}:\n{err}"
        dump.send_signal(signal.SIGTERM)  # candump flushes its log and exits 0
        rc, err = finish(dump, timeout=30)
        assert rc == 0, f"candump exited with {rc}:\n{err}"
    rows = parse_candump_log(log.read_text())
    frames = [(ident, bytes.fromhex(data)) for _, _, (ident, ext, remote, _, data) in rows
              if not (ext or remote)]
    assert len(frames) == len(rows), "candump recorded extended or remote frames"
    return {"plant": plant, "ecu": read_json(tmp / "ecu.json"), "frames": frames}


def test_lockstep_over_vcan0_equals_inprocess_codec_loop(lockstep):
    """The voltages the ECU process commanded over vcan0 (decoded by cantools
    from candump's record) and the plant process applied (its hash) equal the
    in-process loop's through CodecTransport, with no frame lost."""
    plant, ecu = lockstep["plant"], lockstep["ecu"]
    ref = run_semiactive(sil.scenario_for(DURATION, SEED), CodecTransport())
    assert np.ptp(ref.voltages) > 0.5  # the ECU really controls

    commands = [decode(ident, data)[1] for ident, data in lockstep["frames"]
                if ident == COMMAND.frame_id]
    bus_volts = np.array([c["Voltage_FL"] for c in commands], dtype=float)
    assert bus_volts.shape == ref.voltages.shape == (STEPS,)
    assert np.max(np.abs(bus_volts - ref.voltages)) == 0.0
    assert plant["voltages_sha"] == hashlib.sha256(ref.voltages.tobytes()).hexdigest()[:16]
    assert plant["rms_body_accel"] == ref.metrics["rms_body_accel"]

    assert plant["steps"] == plant["sensor_frames_sent"] == plant["commands_received"] == STEPS
    assert (plant["ticks_without_command"], plant["late_commands"],
            plant["command_frames_lost"], plant["crc_errors"]) == (0, 0, 0, 0)
    assert (ecu["sensor_frames"], ecu["sensor_frames_lost"], ecu["crc_errors"]) == (STEPS, 0, 0)
    assert (ecu["commands_sent"], ecu["status_sent"]) == (STEPS, STEPS // STATUS_EVERY)


def test_every_frame_candump_recorded_decodes_with_the_dbc_and_passes_e2e(lockstep):
    """candump, a peer independent of python-can, saw every frame of the run;
    each one decodes with the DBC and carries a valid profile 2 CRC (cantools)
    and the next alive counter of its ID."""
    frames, ecu = lockstep["frames"], lockstep["ecu"]
    counts = Counter(ident for ident, _ in frames)
    assert counts == {COMMAND.frame_id: STEPS, SENSOR_FL.frame_id: STEPS,
                      STATUS_FL.frame_id: STEPS // STATUS_EVERY}
    assert counts[COMMAND.frame_id] + counts[STATUS_FL.frame_id] == \
        ecu["commands_sent"] + ecu["status_sent"]
    last: dict = {}
    for i, (ident, data) in enumerate(frames):
        message, signals = decode(ident, data)
        assert len(data) == message.length, f"frame {i}: {message.name} with DLC {len(data)}"
        assert e2e_ok(message, data), f"frame {i}: {message.name} {data.hex()} fails the CRC"
        if ident in last:
            assert signals["AliveCounter"] == (last[ident] + 1) % 16, f"frame {i}: counter jump"
        last[ident] = signals["AliveCounter"]
        if message in (COMMAND, STATUS_FL):  # a clean run never leaves Active
            assert signals["Mode"] == "Active", f"frame {i}: {message.name} {signals}"


def test_realtime_over_vcan0_reports_latency_and_deadline_misses(vcan_channel, tmp_path):
    """`plant --pacing realtime` over vcan0 completes and reports its latency
    figures and deadline misses. The guest is an emulator on one vCPU, so
    their size says nothing about a real machine: only that they exist and
    are consistent is asserted. (There a round trip takes longer than the
    1 ms tick, so every command after tick 0 is late; the plant measures
    latency over the commands that came in time, and reports null when none
    did.)"""
    duration = 1.2
    steps = int(duration * 1000)
    with ecu_node(vcan_channel, tmp_path / "ecu.json") as ecu:
        plant = run_plant(vcan_channel, duration, SEED, tmp_path / "plant.json",
                          "--pacing", "realtime", timeout=PLANT_TIMEOUT)
        rc, err = finish(ecu, timeout=30)
    assert rc == 0, f"ecu exited with {rc}:\n{err}"
    ecu_stats = read_json(tmp_path / "ecu.json")
    lat = [plant[k] for k in ("latency_p50_us", "latency_p99_us", "latency_max_us")]
    print(f"realtime over {vcan_channel}: latency p50/p99/max {lat} us, "
          f"{plant['deadline_misses']} deadline misses, {plant['late_commands']} late commands")
    assert plant["steps"] == plant["sensor_frames_sent"] == steps
    assert plant["deadline_misses"] == plant["ticks_without_command"] < steps  # tick 0 waits
    assert plant["commands_received"] + plant["deadline_misses"] == steps
    if plant["commands_received"] > 1:  # tick 0 is not a control tick
        assert all(math.isfinite(x) for x in lat) and 0 < lat[0] <= lat[1] <= lat[2]
    else:
        assert lat == [None, None, None]
    # vcan0 drops nothing: the ECU got and answered every sensor frame, and
    # the plant saw its commands (in time or late) without a counter gap.
    assert (ecu_stats["sensor_frames"], ecu_stats["sensor_frames_lost"]) == (steps, 0)
    assert ecu_stats["commands_sent"] == steps
    assert plant["commands_received"] + plant["late_commands"] <= steps
    assert plant["command_frames_lost"] == plant["crc_errors"] == 0


def _inject(cansend: str, channel: str, bus: can.BusABC, payload: bytes) -> dict:
    """cansend one sensor frame; the ECU's command (decoded) and, on every
    STATUS_EVERY-th tick, its status come back."""
    subprocess.run([cansend, channel, cansend_arg(SENSOR_FL.frame_id, payload)],
                   check=True, timeout=30)
    msg = bus.recv(timeout=10)
    assert msg is not None and msg.arbitration_id == COMMAND.frame_id, f"no command: {msg}"
    return decode(msg.arbitration_id, bytes(msg.data))[1]


def test_ecu_reacts_to_a_cansend_frame_with_a_bad_crc(vcan_channel, can_utils, tmp_path):
    """cansend injects sensor frames built from the DBC alone (cantools,
    E2E-protected): 19 valid ones, then one whose CRC is wrong. The ECU
    answers the valid ones in mode Active; the bad one leaves it without new
    data, so it holds its voltage in mode Degraded and its status frame (the
    DBC's Mode and Faults signals) reports Degraded with the CRC fault bit."""
    ticks = 2 * STATUS_EVERY
    payloads = [sensor_frame(k % 16, 9.81 + 0.2 * math.sin(k), 9.81 + 3.0 * math.cos(k))
                for k in range(ticks)]
    bad = bytearray(payloads[-1])
    bad[0] ^= 0xFF
    payloads[-1] = bytes(bad)
    assert all(e2e_ok(SENSOR_FL, p) for p in payloads[:-1]) and not e2e_ok(SENSOR_FL, bad)

    only = [{"can_id": COMMAND.frame_id, "can_mask": 0x7FF, "extended": False},
            {"can_id": STATUS_FL.frame_id, "can_mask": 0x7FF, "extended": False}]
    statuses, commands = [], []
    with can.Bus(interface="socketcan", channel=vcan_channel, can_filters=only) as bus, \
         ecu_node(vcan_channel, tmp_path / "ecu.json", idle_exit=3.0) as ecu:
        for k, payload in enumerate(payloads):
            commands.append(_inject(can_utils["cansend"], vcan_channel, bus, payload))
            if (k + 1) % STATUS_EVERY == 0:
                msg = bus.recv(timeout=10)
                assert msg is not None and msg.arbitration_id == STATUS_FL.frame_id, \
                    f"tick {k + 1}: no status: {msg}"
                assert e2e_ok(STATUS_FL, bytes(msg.data))
                statuses.append(decode(msg.arbitration_id, bytes(msg.data))[1])
        rc, err = finish(ecu, timeout=30)
    assert rc == 0, f"ecu exited with {rc}:\n{err}"

    assert [c["Mode"] for c in commands] == ["Active"] * (ticks - 1) + ["Degraded"]
    assert commands[-1]["Voltage_FL"] == commands[-2]["Voltage_FL"]  # held
    assert [s["Mode"] for s in statuses] == ["Active", "Degraded"]
    assert not statuses[0]["Faults"] & lib.MRS_SUP_FAULT_CRC
    assert statuses[1]["Faults"] & lib.MRS_SUP_FAULT_CRC
    stats = read_json(tmp_path / "ecu.json")
    assert stats["e2e"] == {"INITIAL": 1, "OK": ticks - 2, "WRONG_CRC": 1}
    assert stats["crc_errors"] == 1
