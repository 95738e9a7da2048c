"""python-can's socketcan interface on vcan0, between separate processes."""

from __future__ import annotations

import json
import os
import subprocess

import can
import pytest

from vcan_peer import as_row, expected_frame
from vcan_wait import start_listener


def _first_difference(got: list, want: list) -> str:
    for i, (g, w) in enumerate(zip(got, want)):
        if g != w:
            return f"first difference at frame {i}: got {g}, want {w}"
    return f"got {len(got)} frames, want {len(want)}"


def test_two_processes_exchange_frames_in_order(vcan_channel, peer_cmd):
    """One process sends N frames (standard and extended IDs, DLC 0..8); another
    receives all N in the order sent."""
    n = int(os.environ.get("MRS_VCAN_FRAMES", "1000"))
    rx = start_listener(peer_cmd + ["recv", vcan_channel, str(n), "120"])
    try:
        tx = subprocess.run(peer_cmd + ["send", vcan_channel, str(n)],
                            capture_output=True, text=True, timeout=180)
        assert tx.returncode == 0, f"sender failed:\n{tx.stderr}"
        out, err = rx.communicate(timeout=180)
    finally:
        if rx.poll() is None:
            rx.kill()
            rx.wait()
    assert rx.returncode == 0, f"receiver failed:\n{err}"
    got = json.loads(out.strip().splitlines()[-1])["frames"]
    want = [as_row(expected_frame(i)) for i in range(n)]
    assert got == want, _first_difference(got, want)
    print(f"{n} frames from one process to another, in order")


def test_kernel_filter_set_by_python_can(vcan_channel, can_utils):
    """can_filters become a CAN_RAW_FILTER: only the matching standard ID gets through."""
    only = [{"can_id": 0x123, "can_mask": 0x7FF, "extended": False}]
    with can.Bus(interface="socketcan", channel=vcan_channel, can_filters=only) as bus:
        for frame in ("124#01", "00000123#02", "123#03"):
            subprocess.run([can_utils["cansend"], vcan_channel, frame], check=True, timeout=30)
        msg = bus.recv(timeout=10)
        assert msg is not None, "the matching frame did not arrive"
        assert as_row(msg) == [0x123, False, False, 1, "03"]
        assert bus.recv(timeout=0.5) is None, "a filtered-out frame got through"


def test_send_periodic_through_bcm(vcan_channel):
    """send_periodic (the kernel's broadcast manager) repeats a frame on its own."""
    msg = can.Message(arbitration_id=0x321, is_extended_id=False, data=b"\x01\x02")
    with can.Bus(interface="socketcan", channel=vcan_channel, receive_own_messages=False) as tx, \
         can.Bus(interface="socketcan", channel=vcan_channel) as rx:
        task = tx.send_periodic(msg, period=0.02)
        try:
            got = [rx.recv(timeout=10) for _ in range(5)]
        finally:
            task.stop()
    assert all(m is not None and as_row(m) == [0x321, False, False, 2, "0102"] for m in got), got
    gaps = [b.timestamp - a.timestamp for a, b in zip(got, got[1:])]
    assert all(g > 0 for g in gaps), gaps


def test_canfd_frame(vcan_channel, can_utils):
    """A 64-byte CAN FD frame with bit-rate switch, where vcan0 has the FD MTU."""
    try:
        mtu = int(open(f"/sys/class/net/{vcan_channel}/mtu").read())
    except OSError:
        mtu = 0
    if mtu != 72:
        pytest.skip(f"{vcan_channel} has MTU {mtu}, not 72: classic CAN only "
                    f"(`ip link set {vcan_channel} mtu 72` enables FD)")
    payload = bytes(range(64))
    with can.Bus(interface="socketcan", channel=vcan_channel, fd=True) as bus:
        subprocess.run([can_utils["cansend"], vcan_channel, f"1ABCDE01##1{payload.hex()}"],
                       check=True, timeout=30)
        msg = bus.recv(timeout=10)
    assert msg is not None
    assert (msg.arbitration_id, msg.is_extended_id, msg.is_fd, msg.bitrate_switch) == \
        (0x1ABCDE01, True, True, True)
    assert bytes(msg.data) == payload
