"""The simulated RF receiver against the shared test vectors, through real sockets."""
from __future__ import annotations

import json
import time
from importlib import resources

import pytest
import serial

from soccer_msgs_py import rf_protocol
from soccer_sim.rf_receiver import RfServer, VirtualLine

VECTORS = json.loads(resources.files('soccer_msgs_py').joinpath('data/rf_vectors.json').read_text())['vectors']
BT = 10.0 / 2400.0   # 8N1 at 2400 baud, from the thesis directly


def expected(v: dict) -> list[tuple[int, int, int]]:
    return [(f['robot'], f['way'], f['power']) for f in v['frames']]


def poll_until(server: RfServer, cond, now: float = 0.0, timeout: float = 20.0) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        server.poll(now)
        if cond():
            return True
        time.sleep(0.002)
    return cond()


@pytest.fixture
def server():
    s = RfServer('127.0.0.1', 0)
    yield s
    s.close()


def url(server: RfServer) -> str:
    return f'socket://127.0.0.1:{server.port}'


@pytest.mark.parametrize('v', VECTORS, ids=[v['name'] for v in VECTORS])
def test_line_accepts_exactly_the_vectors_frames_with_their_wheels(v):
    line = VirtualLine()
    line.push(bytes(v['bytes']), 0.0)
    frames = line.due(1e9)
    assert [(f.robot, f.way, f.power) for _, f in frames] == expected(v)
    for (_, f), want in zip(frames, v['frames']):
        assert rf_protocol.wheels(f.way, f.power) == (want['left'], want['right'])


def test_frame_takes_effect_when_its_last_byte_is_in():
    line = VirtualLine()
    two = rf_protocol.encode(0, 8, 10) + rf_protocol.encode(2, 4, 3)
    line.push(two, 1.0)
    assert line.due(1.0 + 6 * BT - 1e-6) == []
    (t1, f1), = line.due(1.0 + 6 * BT)
    assert t1 == pytest.approx(1.0 + 6 * BT) and (f1.robot, f1.way, f1.power) == (0, 8, 10)
    (t2, f2), = line.due(1.0 + 12 * BT)
    assert t2 == pytest.approx(1.0 + 12 * BT) and f2.robot == 2
    # Bytes written later queue behind what is still on the air, then the line idles.
    line.push(rf_protocol.encode(1, 8, 1), 1.0 + 10 * BT)
    (t3, _), = line.due(10.0)
    assert t3 == pytest.approx(1.0 + 18 * BT)
    line.push(rf_protocol.encode(1, 8, 1), 5.0)
    (t4, _), = line.due(10.0)
    assert t4 == pytest.approx(5.0 + 6 * BT)


def test_socket_accepts_exactly_the_vectors_good_frames(server):
    """All vectors through a pyserial socket:// connection, one after the other.

    Between vectors a 0xFF byte: bad in every position of a frame (not a preamble byte, not an
    address, way or power), so the receiver starts each vector afresh as the firmware would.
    """
    stream, want, ends = b'', [], []
    for v in VECTORS:
        stream += bytes(v['bytes'])
        for f in v['frames']:
            want.append((f['robot'], f['way'], f['power']))
        ends.append(len(stream))
        stream += b'\xff'
    port = serial.serial_for_url(url(server), timeout=5)
    port.write(stream)
    port.flush()
    assert poll_until(server, lambda: server.bytes_total == len(stream), now=2.0)
    frames = server.due(2.0 + len(stream) * BT)
    assert [(f.robot, f.way, f.power) for _, f in frames] == want
    # Each frame is stamped with the arrival of its last byte at 2400 baud.
    for t, _ in frames:
        k = round((t - 2.0) / BT)
        assert t == pytest.approx(2.0 + k * BT, abs=1e-9) and 6 <= k <= len(stream)
    port.close()


def test_clients_on_their_own_lines_connect_and_drop_at_any_time(server):
    picks = [VECTORS[0], VECTORS[-1], next(v for v in VECTORS if 'back to back' in v['name'])]
    ports = [serial.serial_for_url(url(server), timeout=5) for _ in picks]
    for p, v in zip(ports, picks):          # interleaved writes on three connections
        p.write(bytes(v['bytes'][:3]))
    for p, v in zip(ports, picks):
        p.write(bytes(v['bytes'][3:]))
    total = sum(len(v['bytes']) for v in picks)
    assert poll_until(server, lambda: server.bytes_total == total)
    got = sorted((f.robot, f.way, f.power) for _, f in server.due(100.0))
    assert got == sorted(sum((expected(v) for v in picks), []))
    for p in ports:
        p.close()
    assert poll_until(server, lambda: server.connected == 0)
    again = serial.serial_for_url(url(server), timeout=5)   # and back again
    again.write(rf_protocol.encode(1, 9, 4))
    assert poll_until(server, lambda: server.bytes_total == total + 6, now=200.0)
    (t, f), = server.due(300.0)
    assert (f.robot, f.way, f.power) == (1, 9, 4) and t == pytest.approx(200.0 + 6 * BT)
    again.close()


def test_a_dropped_half_frame_does_not_spoil_the_next_connection(server):
    a = serial.serial_for_url(url(server), timeout=5)
    a.write(rf_protocol.encode(1, 8, 10)[:4])
    a.flush()
    assert poll_until(server, lambda: server.bytes_total == 4)
    a.close()
    assert poll_until(server, lambda: server.connected == 0)
    b = serial.serial_for_url(url(server), timeout=5)
    b.write(rf_protocol.encode(1, 8, 10)[4:] + rf_protocol.encode(2, 6, 7))
    b.flush()
    assert poll_until(server, lambda: server.bytes_total == 4 + 2 + 6, now=1.0)
    frames = server.due(2.0)
    assert [(f.robot, f.way, f.power) for _, f in frames] == [(2, 6, 7)]
    b.close()


def test_bytes_of_a_client_that_dropped_are_still_played_out(server):
    a = serial.serial_for_url(url(server), timeout=5)
    a.write(rf_protocol.encode(0, 2, 5) * 3)
    a.flush()
    a.close()
    assert poll_until(server, lambda: server.bytes_total == 18 and server.connected == 0)
    assert len(server.due(6 * BT)) == 1       # still on the air after the drop
    assert len(server.due(1.0)) == 2


def test_port_in_use_is_an_error(server):
    with pytest.raises(OSError):
        RfServer('127.0.0.1', server.port)
