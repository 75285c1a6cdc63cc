"""The robot firmware in gpsim against INTERFACES.md (Firmware, RF link) and the shared vectors.

Each test builds one gpsim run: a serial waveform on RC7 made bit by bit at 2400 baud, register
samples at chosen cycles, logged register writes and recorded pins. Times are simulated
cycles (1 us each at 4 MHz), so nothing here depends on the machine's speed.
"""
from __future__ import annotations

import json
import pathlib
import random
import sys
from importlib import resources

import pytest

from soccer_msgs_py import rf_protocol as rf

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / 'firmware'))
import gpsim_harness as gh  # noqa: E402
from gpsim_harness import ms  # noqa: E402

VECTORS = json.loads(resources.files('soccer_msgs_py').joinpath('data/rf_vectors.json').read_text())['vectors']
START = ms(20)           # the firmware is listening well before this (init takes ~1 ms)
QUIET = ms(115)          # longer than the 100 ms run time: motors stopped again


def moving_dirs(way: int) -> tuple[int, int]:
    """The direction each wheel turns on this way (+1/-1/0), from the shared codec's table."""
    return tuple((w > 0) - (w < 0) for w in rf.wheels(way, rf.MAX_POWER))


def stop_writes(result: gh.Result) -> list[int]:
    """Cycles at which the direction pins were all cleared (a stop)."""
    return [w.cycle for w in result.writes_to('portd') if w.value & 0x0F == 0]


# ---------------------------------------------------------------- the shared vectors

@pytest.mark.parametrize('robot', [0, 1, 2, 3])
def test_every_shared_vector(cod, robot):
    """Every vector of rf_vectors.json, in one run per DIP-switch setting (3 = accepts none)."""
    s = gh.Session(cod, robot=robot)
    t, checks = START, []
    for vec in VECTORS:
        # Each vector is for a fresh receiver: 0xFF first ends whatever the last one left
        # half done (it is bad in every state and is not 0x55), as the codec agrees.
        assert rf.StreamDecoder().feed(b'\xff' + bytes(vec['bytes'])) == \
            [rf.Frame(f['robot'], f['way'], f['power']) for f in vec['frames']]
        s.send(b'\xff', at=t - ms(10))
        before = s.sample(t - ms(1))
        end = s.send(bytes(vec['bytes']), at=t)
        after = s.sample(end + ms(3))
        checks.append((vec, before, after))
        t = end + QUIET
    r = s.run()
    assert r.samples[0]['my_robot'] == robot
    failures = []
    for vec, before, after in checks:
        b, a = r.samples[before], r.samples[after]
        mine = [f for f in vec['frames'] if f['robot'] == robot]
        if not gh.motors_stopped(b):
            failures.append(f'{vec["name"]}: motors not stopped before the vector')
        got = (a['frames_ok'] - b['frames_ok']) % 256
        if got != len(mine):
            failures.append(f'{vec["name"]}: accepted {got} frames, want {len(mine)}')
        if mine:
            f = mine[-1]
            why = gh.check_motors(a, f['left'], f['right'], moving_dirs(f['way']))
        else:
            why = None if gh.motors_stopped(a) else 'motors moved on no frame for this robot'
        if why:
            failures.append(f'{vec["name"]}: {why}')
    assert not failures, '\n'.join(failures)
    # the run must have covered every way at several powers for this robot number
    if robot < 3:
        covered = {(f['way'], f['power']) for v, _, _ in checks for f in v['frames'] if f['robot'] == robot}
        assert {w for w, _ in covered} == set(range(1, 10)) and len({p for _, p in covered}) >= 3


# ---------------------------------------------------------------- the 100 ms run time

def test_runs_100_ms_then_stops(cod):
    s = gh.Session(cod, robot=0)
    end = s.send(rf.encode(0, 8, 10), at=START)
    s.sample(end + ms(90))
    s.sample(end + ms(110))
    s.log_writes('frames_ok', 'portd')
    r = s.run()
    assert gh.check_motors(r.samples[0], 10, 10) is None     # still running at 90 ms
    assert gh.motors_stopped(r.samples[1])                  # stopped by 110 ms
    accepted = [w.cycle for w in r.writes_to('frames_ok')][1:]
    assert len(accepted) == 1
    stops = [c for c in stop_writes(r) if c > accepted[0]]
    # the stop comes 100 ms after the frame was accepted (Timer1 one-shot), to within 0.5 ms
    assert abs(stops[0] - accepted[0] - ms(100)) < ms(0.5), (stops[0] - accepted[0])


def test_frames_every_25_ms_keep_the_motors_running(cod):
    """Back-to-back frames (6 bytes = 25 ms at 2400 baud) for 2 s: no stop in between."""
    rnd = random.Random(25)
    s = gh.Session(cod, robot=2)
    cmds = [(rnd.choice([1, 2, 3, 4, 6, 7, 8, 9]), rnd.randrange(1, 11)) for _ in range(80)]
    end = s.send(b''.join(rf.encode(2, w, p) for w, p in cmds), at=START)
    s.sample(end + ms(3))
    s.sample(end + ms(110))
    s.log_writes('frames_ok', *gh.MOTOR_REGS)
    r = s.run()
    states = gh.replay(r.writes, r.samples[0]['pr2'])[1:]
    assert len(states) == len(cmds)
    for (cycle, regs), (way, power) in zip(states, cmds):
        assert gh.check_motors(regs, *rf.wheels(way, power), moving_dirs(way)) is None
    first, last = states[0][0], states[-1][0]
    # from the first frame to the last, nothing stopped the motors (no way here is a stop)
    assert not [c for c in stop_writes(r) if first < c < last + ms(100) - ms(1)]
    assert gh.check_motors(r.samples[0], *rf.wheels(*cmds[-1]), moving_dirs(cmds[-1][0])) is None
    assert gh.motors_stopped(r.samples[1])


def test_frames_with_gaps_below_100_ms_keep_running(cod):
    s = gh.Session(cod, robot=1)
    t = START
    # gap after each 25 ms frame: frame to frame is gap + 25 ms, so all stay below 100 ms
    gaps = [ms(g) for g in (1, 40, 70, 74, 5, 60)]
    for g in gaps:
        t = s.send(rf.encode(1, 7, 3), at=t) + g
    s.log_writes('frames_ok', 'portd')
    s.sample(t + ms(150))
    r = s.run()
    accepted = [w.cycle for w in r.writes_to('frames_ok')][1:]
    assert len(accepted) == len(gaps)
    stops = [c for c in stop_writes(r) if c > accepted[0]]
    assert len(stops) == 1 and abs(stops[0] - accepted[-1] - ms(100)) < ms(0.5)


# ---------------------------------------------------------------- what must change nothing

def test_frames_for_other_robots_change_nothing(cod):
    s = gh.Session(cod, robot=0)
    end = s.send(rf.encode(0, 4, 6), at=START)
    # other robots' frames (and way 5 "stop" for them) from 20 ms on, back to back
    others = b''.join(rf.encode(r, w, 10) for r, w in [(1, 5), (2, 8), (1, 2), (2, 5)] * 3)
    end2 = s.send(others, at=end + ms(20))
    s.sample(end + ms(95))
    s.sample(end + ms(110))
    s.log_writes('frames_ok', 'portd', 'ccpr1l', 'ccpr2l')
    r = s.run()
    assert end2 > end + ms(100)                       # they keep coming past the 100 ms
    assert gh.check_motors(r.samples[0], -6, 6) is None
    assert gh.motors_stopped(r.samples[1])            # they did not restart the 100 ms
    accepted = [w.cycle for w in r.writes_to('frames_ok')][1:]
    assert len(accepted) == 1
    motor_writes = [w for w in r.writes if w.reg in ('portd', 'ccpr1l', 'ccpr2l') and w.cycle > START]
    # only the frame itself and the one stop 100 ms later touched the motors
    assert all(abs(w.cycle - accepted[0]) < ms(0.5) or abs(w.cycle - accepted[0] - ms(100)) < ms(0.5)
               for w in motor_writes), [(w.reg, w.cycle - accepted[0]) for w in motor_writes]


@pytest.mark.parametrize('bad', [
    [0x55, 0x55, 0x55, 40, 0, 5],      # way 0
    [0x55, 0x55, 0x55, 40, 10, 5],     # way 10
    [0x55, 0x55, 0x55, 40, 5, 11],     # way 5 power 11 (INTERFACES.md: every byte is checked)
    [0x55, 0x55, 0x55, 43, 8, 5],      # robot 3
    [0x55, 0x55, 40, 8, 5],            # two preamble bytes
    [0x55, 0x55, 0x55, 40, 8],         # truncated (the next preamble's 0x55 is a bad power)
], ids=['way0', 'way10', 'power11', 'robot3', 'short-preamble', 'truncated'])
def test_bad_frames_change_nothing_and_resync(cod, bad):
    s = gh.Session(cod, robot=0)
    end = s.send(rf.encode(0, 2, 4), at=START)
    s.send(bytes(bad), at=end + ms(30))
    s.sample(end + ms(95))
    s.sample(end + ms(110))
    # then the very next good frame after the bad one is accepted
    end3 = s.send(bytes(bad) + rf.encode(0, 9, 2), at=end + ms(150))
    s.sample(end3 + ms(3))
    r = s.run()
    assert gh.check_motors(r.samples[0], -4, -4) is None      # the bad frame did not change it
    assert gh.motors_stopped(r.samples[1])                    # nor restart the 100 ms
    assert gh.check_motors(r.samples[2], 10, 2) is None       # resynchronised at once
    assert r.samples[2]['frames_ok'] == 2


def test_any_number_of_preamble_bytes(cod):
    """INTERFACES.md: three or more 0x55 are a valid preamble; 300 of them too (a counter
    that wrapped at 256 would miss this one)."""
    s = gh.Session(cod, robot=0)
    t = START
    for n, (way, power) in zip((3, 4, 255, 256, 300), ((8, 1), (2, 2), (4, 3), (6, 4), (9, 5))):
        t = s.send(bytes([0x55] * n) + rf.encode(0, way, power)[3:], at=t)
        s.sample(t + ms(3))
        t += ms(10)
    r = s.run()
    for k, (way, power) in enumerate(((8, 1), (2, 2), (4, 3), (6, 4), (9, 5))):
        assert gh.check_motors(r.samples[k], *rf.wheels(way, power), moving_dirs(way)) is None, k
    assert r.samples[-1]['frames_ok'] == 5


def test_long_garbage_bursts_then_a_good_frame(cod):
    """Random bytes (0x55 and near-addresses common) for ~8 s, then a frame: accepted."""
    rnd = random.Random(877)
    pool = [0x55] * 8 + [39, 40, 41, 42, 43] + list(range(12)) + [0xFF, 0x80]
    s = gh.Session(cod, robot=1)
    t, expect_frames = START, 0
    for _ in range(3):
        junk = bytes(rnd.choice(pool) if rnd.random() < 0.85 else rnd.randrange(256) for _ in range(650))
        # the firmware must accept exactly what the codec finds in the junk, then the frame
        expect_frames += sum(1 for f in rf.StreamDecoder().feed(junk + b'\xff') if f.robot == 1)
        t = s.send(junk + b'\xff' + rf.encode(1, 6, 8), at=t)
        s.sample(t + ms(3))
        t += QUIET
        expect_frames += 1
    r = s.run()
    for k in range(3):
        assert gh.check_motors(r.samples[k], 8, -8) is None
    assert r.samples[-1]['frames_ok'] == expect_frames


def test_line_noise_with_framing_errors_never_locks_it_up(cod):
    """Random edges at random times (not bytes at all): framing errors, then a clean frame."""
    rnd = random.Random(2)
    s = gh.Session(cod, robot=2)
    t = START
    for burst in range(4):
        edges, level, c = [], 1, t
        for _ in range(400):
            c += rnd.randrange(20, 3000)
            level ^= 1
            edges.append((c, level))
        # then the line rests high for 10 ms before a clean frame
        t = s.send(rf.encode(2, 8, 5 + burst), at=s.send_edges(edges, idle_after=ms(10)))
        s.sample(t + ms(3))
        t += ms(5)
    r = s.run()
    for k in range(4):
        assert gh.check_motors(r.samples[k], 5 + k, 5 + k) is None
    assert r.samples[-1]['rx_errors'] > 0       # the noise did produce framing errors


# ---------------------------------------------------------------- reset state, LED, PWM pins

def test_stopped_from_reset_until_the_first_frame_and_the_led_blinks(cod):
    s = gh.Session(cod, robot=0)
    for k in range(1, 60):
        s.sample(ms(50) * k, ('portd', 'ccpr1l', 'ccp1con', 'ccpr2l', 'ccp2con', 'pr2',
                              'trisd', 'trisc', 'trisb', 'portb'))
    first = s.send(rf.encode(0, 8, 10), at=ms(3000))
    s.sample(first + ms(3))
    s.log_writes('portb', 'portd', 'ccpr1l', 'ccpr2l', 'my_robot')
    s.record_pin('portb7')
    r = s.run()
    for regs in r.samples[:-1]:
        assert gh.motors_stopped(regs)
        assert regs['trisd'] & 0x0F == 0, 'RD0..RD3 are outputs'
        assert regs['trisc'] & 0b110 == 0 and regs['trisc'] & 0x80, 'RC1/RC2 out, RC7 (RX) in'
        assert not regs['trisb'] & 0x80 and regs['trisb'] & 0x03 == 0x03, 'RB7 out, RB0..1 in'
    assert gh.check_motors(r.samples[-1], 10, 10) is None
    # nothing but zeros went to the motor registers before the first frame
    assert all(w.value & (0x0F if w.reg == 'portd' else 0xFF) == 0
               for w in r.writes if w.reg in ('portd', 'ccpr1l', 'ccpr2l') and w.cycle < ms(3000))
    assert len(r.writes_to('my_robot')) == 1, 'the chip reset itself (watchdog?)'
    # the LED pin (recorded at the pin itself): toggles at a steady period of about 1 s
    # (the first toggle, ~0.5 s after reset, ends a half period that began during start-up)
    changes = [c for c, _ in r.pins['portb7'] if c > ms(100)]
    assert len(changes) >= 4
    halves = [b - a for a, b in zip(changes, changes[1:])]
    assert all(abs(h - halves[0]) < ms(1) for h in halves), halves
    assert ms(200) < halves[0] < ms(1500)


@pytest.mark.parametrize('way,power', [(8, 3), (4, 7), (9, 1), (2, 10), (7, 5), (6, 0)])
def test_pwm_pins_have_the_commanded_duty(cod, way, power):
    """Measured at the pins RC2 (CCP1, left) and RC1 (CCP2, right) with gpsim's recorder."""
    s = gh.Session(cod, robot=0)
    end = s.send(rf.encode(0, way, power), at=START)
    s.sample(end + ms(50))
    s.record_pin('portc2')
    s.record_pin('portc1')
    r = s.run()
    left, right = rf.wheels(way, power)
    regs = r.samples[0]
    assert gh.check_motors(regs, left, right, moving_dirs(way)) is None
    for pin, want in (('portc2', abs(left)), ('portc1', abs(right))):
        changes = [(c, v) for c, v in r.pins[pin] if end + ms(5) < c < end + ms(50)]
        if want in (0, 10):      # 0 % and 100 %: the pin rests low or high, no toggling
            level = [v for c, v in r.pins[pin] if c <= end + ms(5)][-1]
            assert not changes and level == (want == 10), (pin, level, changes[:3])
            continue
        rises = [c for c, v in changes if v == 1]
        falls = [c for c, v in changes if v == 0]
        period = (rises[-1] - rises[0]) / (len(rises) - 1)
        highs = [f - r0 for r0 in rises for f in falls if 0 < f - r0 < period][:20]
        duty = sum(highs) / len(highs) / period
        # Duty is power/10 of full scale, within one step of the 10-bit PWM (INTERFACES.md)
        # plus one instruction cycle of recording resolution.
        step = 1 / (4 * (regs['pr2'] + 1))
        assert abs(duty - want / 10) <= step + 1 / period, (pin, duty)
        assert abs(period - (regs['pr2'] + 1)) <= 1       # Timer2 period: PR2+1 cycles


def test_robot_answers_only_to_its_own_address(cod):
    """Frames for robots 0, 2 then 1, back to back: robot 1 takes only its own."""
    s = gh.Session(cod, robot=1)
    end = s.send(rf.encode(0, 8, 9) + rf.encode(2, 8, 9) + rf.encode(1, 2, 9), at=START)
    s.sample(end + ms(3))
    r = s.run()
    assert r.samples[0]['my_robot'] == 1 and r.samples[0]['frames_ok'] == 1
    assert gh.check_motors(r.samples[0], -9, -9) is None


def test_robot_number_is_read_at_start_only(cod):
    """Moving the DIP switch from 1 to 2 after start changes nothing until the next reset."""
    s = gh.Session(cod, robot=1)
    s.set_switch(ms(10), 2)
    s.sample(ms(15), ('portb',))
    end = s.send(rf.encode(2, 8, 4) + rf.encode(1, 8, 6), at=START)
    s.sample(end + ms(3))
    r = s.run()
    assert r.samples[0]['portb'] & 0x03 == 2          # the pins did change
    assert r.samples[1]['my_robot'] == 1 and r.samples[1]['frames_ok'] == 1
    assert gh.check_motors(r.samples[1], 6, 6) is None


def test_bytes_from_gpsim_usart_module(cod):
    """The same frames sent by gpsim's own USART model at 2400 baud (not the harness's
    waveform): the firmware's baud rate agrees with an independent UART."""
    s = gh.Session(cod, robot=2, drive_rx=False)
    s.setup('module load usart sender', 'sender.txbaud = 2400', 'node uartline',
            'attach uartline portc7 sender.TXPIN')
    frames = [(2, 9, 3), (1, 8, 8), (2, 4, 10)]
    t = START
    for robot, way, power in frames:
        s.command_at(t, *[f'sender.tx = {b}' for b in rf.encode(robot, way, power)])
        t += ms(40)
        s.sample(t)
    r = s.run()
    samples = [x for x in r.samples if x]
    assert gh.check_motors(samples[0], 10, 3) is None
    assert gh.check_motors(samples[1], 10, 3) is None     # robot 1's frame changed nothing
    assert gh.check_motors(samples[2], -10, 10) is None
    assert samples[2]['frames_ok'] == 2 and samples[2]['rx_errors'] == 0
