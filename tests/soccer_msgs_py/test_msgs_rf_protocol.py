"""The RF codec against the shared vectors, a brute-force reference, and fuzzed streams."""
from __future__ import annotations

import json
import random
from importlib import resources

import pytest

from soccer_msgs_py import rf_protocol as rf

VECTORS = json.loads(resources.files('soccer_msgs_py').joinpath('data/rf_vectors.json').read_text())['vectors']
U = 0x55


def brute_force_frames(data: bytes) -> list[tuple[int, int, int, int]]:
    """Every (end index, robot, way, power) whose last three preamble bytes are 0x55.

    Frame bytes (address, way, power) can never be 0x55, so frames found this way cannot
    overlap, and this is exactly the set a correct state machine accepts.
    """
    out = []
    for i in range(3, len(data) - 2):
        if data[i - 3:i] == b'UUU' and 40 <= data[i] <= 42 and 1 <= data[i + 1] <= 9 \
                and 0 <= data[i + 2] <= 10:
            out.append((i + 2, data[i] - 40, data[i + 1], data[i + 2]))
    return out


@pytest.mark.parametrize('vec', VECTORS, ids=[v['name'] for v in VECTORS])
def test_decoder_matches_vector(vec):
    frames = rf.StreamDecoder().feed(bytes(vec['bytes']))
    assert [(f.robot, f.way, f.power) for f in frames] == \
        [(e['robot'], e['way'], e['power']) for e in vec['frames']]
    for f, e in zip(frames, vec['frames']):
        assert rf.wheels(f.way, f.power) == (e['left'], e['right'])


@pytest.mark.parametrize('vec', VECTORS, ids=[v['name'] for v in VECTORS])
def test_decoder_byte_by_byte_equals_bulk(vec):
    d = rf.StreamDecoder()
    one = [f for b in vec['bytes'] if (f := d.feed_byte(b)) is not None]
    assert one == rf.StreamDecoder().feed(bytes(vec['bytes']))


def test_thesis_example_frame():
    # Thesis 4.3.1: "UUU [40] [4] [10]" turns robot 0 left on the spot at full power.
    assert rf.encode(0, 4, 10) == bytes([0x55, 0x55, 0x55, 40, 4, 10])
    assert rf.wheels(4, 10) == (-10, 10)


def test_encode_round_trip_all():
    for robot in range(3):
        for way in range(1, 10):
            for power in range(11):
                assert rf.StreamDecoder().feed(rf.encode(robot, way, power)) == [rf.Frame(robot, way, power)]


@pytest.mark.parametrize('args', [(3, 8, 10), (-1, 8, 10), (0, 0, 5), (0, 10, 5), (0, 5, 11), (0, 8, -1)])
def test_encode_rejects(args):
    with pytest.raises(ValueError):
        rf.encode(*args)


def test_link_arithmetic():
    assert pytest.approx(1 / 240) == rf.BYTE_TIME_S
    assert pytest.approx(0.025) == rf.FRAME_TIME_S


def _random_stream(rnd: random.Random, n: int) -> bytes:
    # Biased towards the interesting bytes so that near-frames are common.
    pool = [U] * 6 + [40, 41, 42, 43, 39] + list(range(0, 12)) + [255, 128]
    return bytes(rnd.choice(pool) if rnd.random() < 0.8 else rnd.randrange(256) for _ in range(n))


@pytest.mark.parametrize('seed', range(40))
def test_fuzz_against_brute_force(seed):
    rnd = random.Random(seed)
    data = _random_stream(rnd, 2000)
    got = [(i, f.robot, f.way, f.power) for i, f in rf.StreamDecoder().feed_indexed(data)]
    assert got == brute_force_frames(data)
    for _, robot, way, power in got:  # nothing the rules reject is ever returned
        assert 0 <= robot <= 2 and 1 <= way <= 9 and 0 <= power <= 10


@pytest.mark.parametrize('seed', range(20))
def test_good_frames_hidden_in_garbage_all_found(seed):
    rnd = random.Random(1000 + seed)
    data, hidden = bytearray(), []
    for _ in range(50):
        data += _random_stream(rnd, rnd.randrange(0, 30))
        # A frame after garbage: the garbage must end in a way that cannot swallow its
        # preamble (any byte ends a half-built frame), so a separator byte goes first.
        data += bytes([0])
        f = (rnd.randrange(3), rnd.randrange(1, 10), rnd.randrange(11))
        data += rf.encode(*f)
        hidden.append((len(data) - 1, *f))
    got = {(i, f.robot, f.way, f.power) for i, f in rf.StreamDecoder().feed_indexed(bytes(data))}
    assert set(hidden) <= got


def test_split_feeds_never_return_partial_frames():
    rnd = random.Random(7)
    data = b''.join(rf.encode(rnd.randrange(3), rnd.randrange(1, 10), rnd.randrange(11)) for _ in range(100))
    whole = rf.StreamDecoder().feed(data)
    d, pieces, pos = rf.StreamDecoder(), [], 0
    while pos < len(data):
        k = rnd.randrange(1, 9)
        pieces += d.feed(data[pos:pos + k])
        pos += k
    assert pieces == whole and len(whole) == 100


def test_way_table_matches_interfaces_prose():
    # INTERFACES.md: 7 forward left = left wheel at power, right full; 9 its mirror; 1 and 3
    # backward mirrors; 5 stop.
    assert rf.wheels(7, 3) == (3, 10)
    assert rf.wheels(9, 3) == (10, 3)
    assert rf.wheels(1, 3) == (-3, -10)
    assert rf.wheels(3, 3) == (-10, -3)
    assert rf.wheels(5, 10) == (0, 0)
    assert rf.wheels(8, 0) == (0, 0)
