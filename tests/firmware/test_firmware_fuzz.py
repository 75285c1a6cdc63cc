"""Fuzz: the same random byte streams into the firmware (in gpsim) and into the Python
streaming decoder; both must accept exactly the same frames, at the same byte, with the
wheels the codec's table gives.

The firmware's acceptances are read from its good-frame counter's writes (logged by gpsim
with their cycle) and the motor registers at that moment; a cycle maps to the byte whose
stop bit had just been received.
"""
from __future__ import annotations

import bisect
import pathlib
import random
import sys

import pytest

from soccer_msgs_py import rf_protocol as rf

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / 'firmware'))
import gpsim_harness as gh  # noqa: E402
from gpsim_harness import ms  # noqa: E402

U = rf.PREAMBLE_BYTE




def random_stream(rnd: random.Random, n: int) -> bytes:
    """Biased towards the bytes that matter so near-frames are common, with real frames
    (for any robot, sometimes with a longer preamble) mixed in."""
    pool = [U] * 7 + [39, 40, 41, 42, 43] + list(range(0, 12)) + [255, 128]
    out = bytearray()
    while len(out) < n:
        if rnd.random() < 0.15:
            out += bytes([U] * rnd.randrange(0, 3)) + rf.encode(rnd.randrange(3), rnd.randrange(1, 10),
                                                                rnd.randrange(11))
        else:
            out.append(rnd.choice(pool) if rnd.random() < 0.85 else rnd.randrange(256))
    return bytes(out[:n])


def moving_dirs(way: int) -> tuple[int, int]:
    return tuple((w > 0) - (w < 0) for w in rf.wheels(way, rf.MAX_POWER))


def run_stream(cod, robot: int, data: bytes, gaps: list[int] | None = None):
    """Sends data (back to back, or with gaps[i] idle cycles before byte i) and returns the
    firmware's acceptances as (byte index, registers), plus the final sample."""
    s = gh.Session(cod, robot=robot)
    starts, t = [], ms(20)
    for i, b in enumerate(data):
        t += gaps[i] if gaps else 0
        starts.append(t)
        t = s.send(bytes([b]), at=t)
    s.log_writes('frames_ok', *gh.MOTOR_REGS)
    s.sample(t + ms(3))
    r = s.run()
    # A byte is in RCREG once its stop bit has been sampled (~9.5 bit times after its start).
    ready = [c + 9 * gh.BIT_CYCLES for c in starts]
    accepted = []
    for cycle, regs in gh.replay(r.writes, r.samples[0]['pr2'])[1:]:
        accepted.append((bisect.bisect_right(ready, cycle) - 1, regs))
    return accepted, r.samples[0]


def compare(robot: int, data: bytes, accepted, final) -> list[str]:
    want = [(i, f) for i, f in rf.StreamDecoder().feed_indexed(data) if f.robot == robot]
    problems = []
    if [i for i, _ in accepted] != [i for i, _ in want]:
        problems.append(f'firmware accepted frames ending at bytes {[i for i, _ in accepted]}, '
                        f'the decoder {[i for i, _ in want]}')
    for (i, regs), (_, f) in zip(accepted, want):
        why = gh.check_motors(regs, *rf.wheels(f.way, f.power), moving_dirs(f.way))
        if why:
            problems.append(f'frame {f} ending at byte {i}: {why}')
    if final['frames_ok'] != len(want) % 256:
        problems.append(f'frames_ok {final["frames_ok"]}, want {len(want)}')
    if final['rx_errors']:
        problems.append(f'{final["rx_errors"]} receive errors on a clean line')
    return problems


@pytest.mark.parametrize('seed', range(20))
def test_fuzz_back_to_back_bytes(cod, seed):
    rnd = random.Random(5000 + seed)
    robot = seed % 3
    data = random_stream(rnd, 3000)
    want = [f for f in rf.StreamDecoder().feed(data) if f.robot == robot]
    assert len(want) >= 10          # the stream does exercise acceptance
    accepted, final = run_stream(cod, robot, data)
    assert not compare(robot, data, accepted, final)


@pytest.mark.parametrize('seed', range(4))
def test_fuzz_with_idle_gaps_between_bytes(cod, seed):
    """Timing must not matter: random idle time (0..30 ms) between bytes."""
    rnd = random.Random(7000 + seed)
    robot = seed % 3
    data = random_stream(rnd, 500)
    gaps = [rnd.choice([0, 0, 0, rnd.randrange(1, ms(30))]) for _ in data]
    accepted, final = run_stream(cod, robot, data, gaps)
    assert not compare(robot, data, accepted, final)


def test_fuzz_robot_3_accepts_nothing(cod):
    rnd = random.Random(3)
    data = random_stream(rnd, 1500)
    assert rf.StreamDecoder().feed(data)          # there are frames, for robots 0..2
    accepted, final = run_stream(cod, None, data)
    assert accepted == [] and final['frames_ok'] == 0 and final['my_robot'] == 3
