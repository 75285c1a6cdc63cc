"""The RF link scheduler core (no rclpy), driven by a virtual clock.

Expectations are independent of the code under test: frames are decoded by the shared
StreamDecoder and compared with bytes built by hand from INTERFACES.md; byte rates are
checked over every window by brute force; the choice "repeat instead of a pending change" is
checked against an exhaustive search over the orders of the next slots.
"""
from __future__ import annotations

import itertools
import math
import random

import pytest

from soccer_msgs_py import rf_protocol as rf
from soccer_rf_bridge.scheduler import LinkScheduler, Pacer, percentile, validate

T = 6 / 240.0        # a frame at 2400 baud 8N1 (thesis 2.3): 6 bytes of 10 bits
BYTE_RATE = 240.0


def run(s: LinkScheduler, t0: float, t1: float, dt: float = 0.025, feed=None, jitter=None,
        rng: random.Random | None = None):
    """Polls s at ticks from t0 to t1 (optionally late by jitter(rng)); feed(t) before each."""
    out, k = [], 0
    while True:
        t = t0 + k * dt
        if t > t1 + 1e-9:
            return out
        if jitter is not None:
            t += jitter(rng)
        if feed is not None:
            feed(t)
        out += [(t, f) for f in s.poll(t)]
        k += 1


def max_bytes_over_window(times: list[float], nbytes: int, w: float) -> int:
    """Most bytes written within any closed window of length w (brute force)."""
    best = 0
    for i, a in enumerate(times):
        best = max(best, nbytes * sum(1 for b in times[i:] if b <= a + w + 1e-12))
    return best


# --- the frame itself ------------------------------------------------------------------------
def test_thesis_frame_on_the_wire():
    # Thesis 4.3.1: "UUU [40] [4] [10]" turns robot 0 left at full power.
    s = LinkScheduler()
    assert s.command(0, [4, 10], 0.0) is None
    (f,) = s.poll(0.0)
    assert f.data == bytes([0x55, 0x55, 0x55, 40, 4, 10])
    assert (f.robot, f.way, f.power, f.kind) == (0, 4, 10, 'change')


@pytest.mark.parametrize('robot', [0, 1, 2])
def test_every_command_encodes_exactly(robot):
    for way in range(1, 10):
        for power in range(11):
            s = LinkScheduler()
            s.command(robot, bytes([way, power]), 1.0)
            (f,) = s.poll(1.0)
            assert f.data == b'UUU' + bytes([40 + robot, way, power])
            assert rf.StreamDecoder().feed(f.data) == [rf.Frame(robot, way, power)]


# --- validation ------------------------------------------------------------------------------
@pytest.mark.parametrize('robot,data', [
    (0, [0, 5]), (0, [10, 5]), (0, [5, 11]), (0, [8, 255]), (0, [8]), (0, [8, 5, 1]), (0, []),
    (3, [8, 5]), (-1, [8, 5]), (7, [8, 5])])
def test_invalid_commands_never_transmitted(robot, data):
    s = LinkScheduler()
    why = s.command(robot, data, 0.0)
    assert isinstance(why, str) and why
    assert s.rejects == 1
    assert run(s, 0.0, 1.0) == []


def test_robot_outside_robot_ids_rejected():
    s = LinkScheduler(robot_ids=[0, 2])
    assert s.command(1, [8, 5], 0.0) is not None
    assert s.command(2, [8, 5], 0.0) is None
    frames = [f for _, f in run(s, 0.0, 0.5)]
    assert frames and {f.robot for f in frames} == {2}
    assert validate(1, [8, 5], [0, 2]) is not None and validate(2, [8, 5], [0, 2]) is None


@pytest.mark.parametrize('kwargs', [dict(robot_ids=[3]), dict(robot_ids=[]), dict(max_age=0),
                                    dict(stop_frames=0), dict(baud=0), dict(burst_frames=0),
                                    dict(max_gap=0.01)])
def test_bad_configuration_raises(kwargs):
    with pytest.raises(ValueError):
        LinkScheduler(**kwargs)


def test_invalid_command_does_not_replace_the_valid_one():
    s = LinkScheduler(robot_ids=[0])
    s.command(0, [8, 5], 0.0)
    s.command(0, [8, 11], 0.001)
    frames = [f for _, f in run(s, 0.0, 0.1, feed=lambda t: None)]
    assert frames and all((f.way, f.power) == (8, 5) for f in frames)


# --- pacing ----------------------------------------------------------------------------------
@pytest.mark.parametrize('seed', range(4))
def test_pacing_long_run_exact_and_bounded_over_every_window(seed):
    """Irregular ticks (1..35 ms apart): 240 B/s in the long run, never more in any window
    than 240 B/s allows plus the documented burst (burst_frames frames + lead)."""
    rng = random.Random(seed)
    lead = 0.0125
    s = LinkScheduler(robot_ids=[0, 1, 2], lead=lead)
    times, t, k = [], 0.0, 0
    while t < 20.0:
        for r in range(3):
            s.command(r, [8, 1 + (k + r) % 10], t)
        times += [t for _ in s.poll(t)]
        t += rng.uniform(0.001, 0.035)
        k += 1
    span = times[-1] - times[0]
    assert len(times) * 6 / span == pytest.approx(BYTE_RATE, rel=0.01)
    for w in (0.0, 0.01, 0.025, 0.1, 0.5, 1.0, 3.0):
        assert max_bytes_over_window(times, 6, w) <= BYTE_RATE * (w + lead) + 6 * 2 + 1e-6


def test_regular_ticks_one_frame_per_tick():
    s = LinkScheduler(lead=0.0125)
    sent = run(s, 0.0, 2.0, dt=T, feed=lambda t: [s.command(r, [8, 5], t) for r in range(3)])
    times = [t for t, _ in sent]
    assert len(times) == len(set(times)) == round(2.0 / T) + 1
    assert all(b - a == pytest.approx(T) for a, b in zip(times, times[1:]))


def test_coarse_ticks_carry_the_full_rate():
    # A clock that moves 40 ms at a time (a simulator publishing /clock once an image): 1.6
    # frames per tick on average.
    s = LinkScheduler(lead=0.0125)
    sent = run(s, 0.0, 4.0, dt=0.04, feed=lambda t: [s.command(r, [8, 5], t) for r in range(3)])
    assert len(sent) / 4.0 == pytest.approx(40.0, abs=0.5)
    per_tick = [sum(1 for t, _ in sent if t == tt) for tt in sorted({t for t, _ in sent})]
    assert max(per_tick) <= 2


def test_no_burst_after_idle_or_stall():
    p = Pacer(burst_frames=2)
    assert p.ready(0.0)
    p.consume(0.0)
    p.idle(0.0)
    # Ten seconds of nothing to send: one frame now, the next only a frame time later.
    assert p.ready(10.0)
    p.consume(10.0)
    p.idle(10.0)
    assert not p.ready(10.0) and not p.ready(10.0 + T - 0.001)
    assert p.ready(10.0 + T)
    # A stall while busy (credit saved) is made up by at most burst_frames frames at once.
    assert p.ready(10.0 + T)
    p.consume(10.0 + T)
    n = 0
    while p.ready(20.0) and n < 10:
        p.consume(20.0)
        n += 1
    assert n == 2


def test_clock_going_back_drops_commands_from_the_future():
    s = LinkScheduler(robot_ids=[0])
    s.command(0, [8, 5], 100.0)
    assert len(s.poll(100.0)) == 1
    # The clock restarts at 0 with no new command: robot 0 gets stop frames, not motion.
    frames = [f for _, f in run(s, 0.0, 1.0)]
    assert frames and all((f.way, f.power) == (5, 0) for f in frames)
    assert len(frames) == s.stop_frames


def test_clock_going_back_resets_pacing():
    s = LinkScheduler()
    s.command(0, [8, 5], 5.0)
    assert len(s.poll(5.0)) == 1
    s.command(0, [8, 6], 1.0)  # e.g. a simulation restarted
    assert len(s.poll(1.0)) == 1
    assert s.poll(1.0) == []


# --- freshness, changes first ----------------------------------------------------------------
def behaviour_feed(s: LinkScheduler, rng: random.Random, hold: float = 0.3, n: int = 3,
                   frame: float = 0.04, phase: float = 0.013):
    """Commands on every image (25 Hz) for n robots, each value held ~hold s (exponential)."""
    state = {r: [(8, 5), 0.0] for r in range(n)}
    log: list[tuple[float, int, tuple[int, int]]] = []
    next_img = [phase]

    def feed(t: float) -> None:
        while next_img[0] <= t:
            ti = next_img[0]
            for r in range(n):
                if ti >= state[r][1]:
                    state[r][0] = (rng.choice([1, 2, 3, 4, 6, 7, 8, 9]), rng.randint(0, 10))
                    state[r][1] = ti + rng.expovariate(1.0 / hold)
                s.command(r, list(state[r][0]), ti)
                log.append((ti, r, tuple(state[r][0])))
            next_img[0] += frame
    return feed, log


@pytest.mark.parametrize('seed', range(3))
@pytest.mark.parametrize('max_gap', [0.1, 0.075])
def test_every_robot_refreshed_within_max_gap(seed, max_gap):
    rng = random.Random(seed)
    s = LinkScheduler(max_gap=max_gap, lead=0.0125)
    feed, _ = behaviour_feed(s, rng)
    sent = run(s, 0.0, 10.0, dt=T, feed=feed)
    for r in range(3):
        starts = [f.start for _, f in sent if f.robot == r]
        assert max(b - a for a, b in zip(starts, starts[1:])) <= max_gap + 1e-9
    assert len(sent) / 10.0 == pytest.approx(40.0, abs=0.2)


def _feasible_by_search(deadlines: list[float], first: float) -> bool:
    """Is there any order of the next len(deadlines) slots meeting every deadline?"""
    return any(all(first + i * T <= d + 1e-6 for i, d in enumerate(order))
               for order in itertools.permutations(deadlines))


def test_repeat_chosen_over_a_change_only_when_the_change_would_break_a_deadline():
    rng = random.Random(7)
    # Refreshes of up to 4 slots (100 ms) fit within this max_gap less the margin: the
    # scheduler has a choice to make.
    s = LinkScheduler(lead=0.0125, max_gap=0.105)
    feed, _ = behaviour_feed(s, rng, hold=0.15)
    t, k, checked = 0.0, 0, 0
    while t < 8.0:
        feed(t)
        s._update(t)
        live = {r: st for r, st in s.robots.items() if st.live}
        pending = [r for r, st in live.items() if st.cmd != st.on_air]
        # deadlines on the ends of the robots' last frames (t_slot), planned gap plan_gap
        deadlines = {r: st.t_slot + s.plan_gap for r, st in live.items()
                     if st.t_slot is not None and st.chain}
        for f in s.poll(t):
            if f.kind == 'repeat' and pending:
                checked += 1
                for c in pending:
                    others = [d for q, d in deadlines.items() if q != c]
                    # c in this slot: the others' frames end from the next slot's end on
                    assert not _feasible_by_search(others, f.slot + 2 * T)
        k += 1
        t = k * T
    assert checked > 10  # the situation did arise


def test_changes_go_before_round_robin_would_send_them():
    """Behaviour-like load: median command age well below plain round robin's cycle."""
    rng = random.Random(3)
    s = LinkScheduler(lead=0.0125, max_gap=0.105)   # room for 4-slot refreshes
    feed, log = behaviour_feed(s, rng)
    sent = run(s, 0.0, 20.0, dt=T, feed=feed)
    ages = []
    last: dict[int, tuple] = {}
    for ta, r, v in log:  # independent age: arrival of a new value -> first frame with it
        if last.get(r) != v:
            nxt = [f.start for _, f in sent if f.robot == r and f.start >= ta - 1e-9
                   and (f.way, f.power) == v]
            if nxt:
                ages.append(nxt[0] - ta)
        last[r] = v
    # Round robin serves a robot every 3 slots: a change waits 1.5 slots on median, and more
    # on the tick grid. Changes first should do far better than that.
    assert percentile(ages, 50) < 1.0 * T
    assert percentile(ages, 95) < 3.0 * T


def test_latest_command_wins():
    s = LinkScheduler(robot_ids=[0])
    s.command(0, [8, 3], 0.0)
    s.command(0, [8, 4], 0.001)
    s.command(0, [6, 7], 0.002)
    (f,) = s.poll(0.002)
    assert (f.way, f.power) == (6, 7)
    assert f.age == pytest.approx(T)   # at the robot: the frame's last byte


def test_unchanged_command_refresh_is_a_repeat():
    s = LinkScheduler(robot_ids=[0])
    sent = run(s, 0.0, 0.1, dt=T, feed=lambda t: s.command(0, [8, 5], t))
    kinds = [f.kind for _, f in sent]
    assert kinds[0] == 'change' and set(kinds[1:]) == {'repeat'}


# --- stopping --------------------------------------------------------------------------------
def test_stale_commands_get_stop_frames_then_silence():
    s = LinkScheduler(max_age=0.15, stop_frames=3, lead=0.0125)
    last = 1.0
    sent = run(s, 0.0, 3.0, dt=T,
               feed=lambda t: [s.command(r, [8, 7], t) for r in range(3)] if t <= last else None)
    motion_late = [(t, f) for t, f in sent
                   if t > last + 0.15 + 1e-9 and (f.way, f.power) != (5, 0)]
    assert motion_late == []
    for r in range(3):
        stops = [t for t, f in sent if t > last and f.robot == r and (f.way, f.power) == (5, 0)]
        assert len(stops) == 3
        assert stops[0] <= last + 0.15 + 4 * T  # at once, within the next slots
    assert max(t for t, _ in sent) < last + 0.15 + 12 * T  # then silence
    assert not s.pending(3.0)


def test_soccer_stop_stops_everyone_and_holds():
    s = LinkScheduler(stop_frames=2, lead=0.0125)
    t_stop, t_go = 1.0, 2.0

    def feed(t):
        for r in range(3):
            s.command(r, [8, 9], t)
        if abs(t - t_stop) < 1e-9:
            s.set_stop(True, t)
        if abs(t - t_go) < 1e-9:
            s.set_stop(False, t)
    sent = run(s, 0.0, 3.0, dt=T, feed=feed)
    held = [f for t, f in sent if t_stop - 1e-9 <= t < t_go - 1e-9]
    assert [(f.robot, f.way, f.power) for f in held[:3]] == [(0, 5, 0), (1, 5, 0), (2, 5, 0)]
    assert len(held) == 6 and all((f.way, f.power) == (5, 0) for f in held)
    after = [f for t, f in sent if t >= t_go - 1e-9]
    assert {f.robot for f in after[:3]} == {0, 1, 2}
    assert all((f.way, f.power) == (8, 9) for f in after)


def test_stop_reaches_robots_that_never_had_a_command():
    s = LinkScheduler(stop_frames=1)
    s.set_stop(True, 0.0)
    frames = [f for _, f in run(s, 0.0, 0.5, dt=T)]
    assert sorted(f.robot for f in frames) == [0, 1, 2]
    assert all((f.way, f.power) == (5, 0) for f in frames)


def test_link_reset_resends_from_scratch():
    s = LinkScheduler(robot_ids=[0, 1])
    sent = run(s, 0.0, 0.5, dt=T, feed=lambda t: [s.command(r, [8, 5], t) for r in (0, 1)])
    assert sent
    s.link_reset(0.5)
    fs = s.poll(0.5)
    assert len(fs) == 1 and fs[0].kind == 'change'


def test_percentile_matches_definition():
    assert math.isnan(percentile([], 50))
    assert percentile([3, 1, 2], 50) == 2
    assert percentile([0, 10], 95) == pytest.approx(9.5)


def test_coarse_ticks_keep_arrival_gaps_within_the_robot_timeout():
    """Lockstep simulation: the clock moves 40 ms a step and frames written in one tick
    arrive together at that tick. No robot may then go 100 ms without a frame's arrival."""
    rng = random.Random(5)
    s = LinkScheduler(lead=0.0125)
    feed, _ = behaviour_feed(s, rng)
    sent = run(s, 0.0, 10.0, dt=0.04, feed=feed)
    for r in range(3):
        arrivals = [t for t, f in sent if f.robot == r and t > 0.5]
        assert max(b - a for a, b in zip(arrivals, arrivals[1:])) <= 0.1 + 1e-9
    assert len(sent) / 10.0 == pytest.approx(40.0, abs=0.5)


# --- packets ---------------------------------------------------------------------------------
TRIPLE = 3 / 240.0   # one address/way/power triple on the wire
TICK_P = TRIPLE      # the packed format's tick


def packed(**kw) -> LinkScheduler:
    from soccer_rf_bridge.scheduler import default_lead
    kw.setdefault('lead', default_lead('packed', TICK_P))
    return LinkScheduler(frame_format='packed', tick=TICK_P, **kw)


def run_packets(s: LinkScheduler, t0: float, t1: float, dt: float = TICK_P, feed=None,
                jitter=None, rng=None):
    """Polls at ticks; returns [(write time, SentPacket)]."""
    out, k = [], 0
    while True:
        t = t0 + k * dt
        if t > t1 + 1e-9:
            return out
        if jitter is not None:
            t += jitter(rng)
        if feed is not None:
            feed(t)
        out += [(t, p) for p in s.poll_packets(t)]
        k += 1


def wire(sent) -> tuple[bytes, list[tuple[float, rf.Frame]]]:
    """The byte stream and the triples a receiver decodes from it, each with the time its
    last byte is in (bytes leave at 240 B/s behind each other, from their write time)."""
    data, times, free = bytearray(), [], -math.inf
    for t, p in sent:
        start = max(t, free)
        for i in range(len(p.data)):
            times.append(start + (i + 1) / BYTE_RATE)
        free = start + len(p.data) / BYTE_RATE
        data += p.data
    return bytes(data), [(times[i], f) for i, f in rf.StreamDecoder().feed_indexed(bytes(data))]


def test_packets_on_the_wire_are_what_the_receivers_decode():
    rng = random.Random(2)
    s = packed()
    feed, log = behaviour_feed(s, rng, hold=0.1)
    sent = run_packets(s, 0.0, 5.0, feed=feed)
    data, got = wire(sent)
    frames = [f for _, p in sent for f in p.frames]
    assert [(f.robot, f.way, f.power) for f in frames] == [(g.robot, g.way, g.power)
                                                            for _, g in got]
    published = {(r, v) for _, r, v in log} | {(r, (5, 0)) for r in range(3)}
    assert all((f.robot, (f.way, f.power)) in published for f in frames)
    # Packets of one to three triples (a robot may come twice: a change right after its
    # refresh goes at once).
    starts = [i for i, (_, p) in enumerate(sent) if not p.continues]
    sizes = [b - a for a, b in zip(starts, starts[1:] + [len(sent)])]
    assert set(sizes) <= {1, 2, 3} and 3 in sizes
    assert data.count(b'UUU') == len(starts)


@pytest.mark.parametrize('seed', range(3))
@pytest.mark.parametrize('ticks', ['ideal', 'jitter', 'lockstep'])
def test_packets_refresh_every_robot_within_its_timeout_at_the_receiver(seed, ticks):
    """Behaviour-like load; the receiver's clock: no live robot waits 100 ms for a triple,
    even when the ticks come late or in 40 ms steps."""
    rng = random.Random(seed)
    dt = 0.04 if ticks == 'lockstep' else TICK_P
    s = packed()
    feed, _ = behaviour_feed(s, rng)
    jit = (lambda g: g.uniform(0.0, 0.008)) if ticks == 'jitter' else None
    sent = run_packets(s, 0.0, 10.0, dt=dt, feed=feed, jitter=jit, rng=random.Random(seed))
    _, got = wire(sent)
    for r in range(3):
        ts = [t for t, f in got if f.robot == r and t > 0.5]
        assert max(b - a for a, b in zip(ts, ts[1:])) < rf.TIMEOUT_S, r


def _brute_force_ok(deadlines: list[float], end: float, open_triples: int) -> bool:
    """Can the robots with these deadlines be served in some order, back to back from `end`,
    the open packet taking up to 3 - open_triples more triples and new packets after it?"""
    for order in itertools.permutations(deadlines):
        t, n, ok = end, open_triples, True
        for d in order:
            t += TRIPLE if 0 < n < 3 else 2 * TRIPLE
            n = n + 1 if 0 < n < 3 else 1
            ok &= t <= d + 1e-6
        if ok:
            return True
    return False


def test_packets_repeat_over_a_change_only_when_the_change_would_break_a_deadline():
    """Whenever a refresh goes while a change waits, serving the change instead would have
    left some robot without a triple in time: checked against every order of the others."""
    rng = random.Random(11)
    s = packed(max_gap=0.06)   # tight deadlines: the situation arises often
    feed, _ = behaviour_feed(s, rng, hold=0.1)
    t, k, checked = 0.0, 0, 0
    while t < 8.0:
        feed(t)
        s._update(t)
        pending = [r for r, st in s.robots.items() if st.live and st.cmd != st.on_air]
        gap = min(s.max_gap, rf.TIMEOUT_S - 1 / BYTE_RATE)
        deadlines = {r: st.t_end + gap for r, st in s.robots.items()
                     if st.live and st.chain and st.t_end is not None}
        open_before = s._open
        for p in s.poll_packets(t):
            f = p.frames[0]
            if f.kind == 'repeat' and pending:
                checked += 1
                for c in pending:
                    end = p.start + (TRIPLE if p.continues else 2 * TRIPLE)
                    n = open_before + 1 if p.continues else 1
                    assert not _brute_force_ok([d for q, d in deadlines.items() if q != c],
                                               end, n)
            open_before = s._open
            pending = [r for r in pending if r != f.robot]
        k += 1
        t = k * TICK_P
    assert checked > 5


def test_packets_link_free_when_nothing_changes():
    """Unchanged commands: a refresh about every 90 ms per robot (inside the robots' 100 ms),
    all three in one packet, and the link free in between (thesis frames: all of it)."""
    s = packed()
    sent = run_packets(s, 0.0, 5.0, feed=lambda t: [s.command(r, [8, 5], t) for r in range(3)])
    busy = [(t, p) for t, p in sent if t > 1.0]
    nbytes = sum(len(p.data) for _, p in busy)
    assert nbytes / 4.0 <= 0.6 * BYTE_RATE        # 12 bytes per ~90 ms
    opens = sum(not p.continues for _, p in busy)
    assert abs(3 * opens - len(busy)) <= 2    # packets of three (the window cuts one)


def test_packets_a_change_goes_in_the_next_triple():
    s = packed()
    run_packets(s, 0.0, 2.0, feed=lambda t: [s.command(r, [8, 5], t) for r in range(3)])
    # robot 1 changes at a random moment; its triple ends within two triple times (plus a
    # preamble if a packet must open) and a tick
    for t_c in (2.0031, 2.3517, 2.6799):
        s.command(1, [2, 7], t_c)
        got = run_packets(s, t_c + 1e-4, t_c + 0.2, feed=lambda t, s=s: [
            s.command(r, [8, 5] if r != 1 else [2, 7], t) for r in range(3)])
        f = next(f for _, p in got for f in p.frames if f.robot == 1 and f.kind == 'change')
        assert f.end - t_c <= TICK_P + 4 * TRIPLE + 1e-6
        run_packets(s, t_c + 0.2, t_c + 0.3,
                    feed=lambda t: [s.command(r, [8, 5], t) for r in range(3)])


def test_packets_stop_every_robot_on_soccer_stop_in_one_packet():
    s = packed(stop_frames=2)
    run_packets(s, 0.0, 1.0, feed=lambda t: [s.command(r, [8, 9], t) for r in range(3)])
    s.set_stop(True, 1.0)
    sent = run_packets(s, 1.0, 1.5)
    frames = [f for _, p in sent for f in p.frames]
    assert sorted(f.robot for f in frames[:3]) == [0, 1, 2]
    assert len(frames) == 6 and all((f.way, f.power) == (5, 0) for f in frames)
    # the first three in one packet: one preamble, then the others' triples follow it
    assert [p.continues for _, p in sent[:3]] == [False, True, True]


@pytest.mark.parametrize('fmt', ['thesis', 'packed'])
def test_stop_all_reaches_every_robot(fmt):
    """The bridge shutting down: stop_frames stop triples to every robot, nothing else."""
    s = LinkScheduler(frame_format=fmt, stop_frames=3)
    run(s, 0.0, 0.5, feed=lambda t: [s.command(r, [8, 9], t) for r in range(3)])
    s.stop_all(0.5)
    frames = [f for _, f in run(s, 0.5, 1.5)]
    assert [(f.way, f.power) for f in frames] == [(5, 0)] * 9
    assert sorted(f.robot for f in frames) == [0, 0, 0, 1, 1, 1, 2, 2, 2]
    assert not s.pending(1.5)


@pytest.mark.parametrize('fmt', ['thesis', 'packed'])
@pytest.mark.parametrize('phases', [(0.0, 0.0, 0.0), (0.0, 0.013, 0.027), (0.03, 0.02, 0.01)])
def test_no_robot_starves_when_every_command_changes(fmt, phases):
    """Issue 17: commands for robots 0, 1, 2 at 25 Hz, each a new value every time, arriving
    together or staggered: every robot gets a triple within its 100 ms throughout."""
    tick = rf.FRAME_TIME_S if fmt == 'thesis' else TICK_P
    from soccer_rf_bridge.scheduler import default_lead
    s = LinkScheduler(frame_format=fmt, tick=tick, lead=default_lead(fmt, tick))
    k = dict.fromkeys(range(3), 0)
    nxt = dict(enumerate(phases))

    def feed(t):
        for r in range(3):
            while nxt[r] <= t:
                s.command(r, [8, (k[r] + r) % 11], nxt[r])
                k[r] += 1
                nxt[r] += 0.04
    sent = run_packets(s, 0.0, 4.0, dt=tick, feed=feed)
    _, got = wire(sent)
    for r in range(3):
        ts = [t for t, f in got if f.robot == r and t > 0.2]
        assert len(ts) >= 4.0 / 0.1
        assert max(b - a for a, b in zip(ts, ts[1:])) < rf.TIMEOUT_S, r
