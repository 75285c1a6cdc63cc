"""The RF link scheduler: which robots' triples go on the 2400-baud wire next, and when.

Pure Python, no rclpy: the caller passes the time (seconds on any monotonic clock, the node's
ROS clock in the node) to every call, so it runs the same on wall time, simulated time and in
a benchmark's virtual time.

The limit (thesis 2.1.2, 2.3, 4.3.1; INTERFACES.md, RF link): 8N1 at 2400 baud is 240 bytes/s;
a robot stops 100 ms after its last good triple. Two formats (`rf_protocol.FrameFormat`):
- thesis: UUU + one triple, 6 bytes = 25 ms, 40 frames/s for all robots; keeping three robots
  alive takes 30 of them (75 % of the link).
- packed: UUU + one to three triples, 6/9/12 bytes = 25/37.5/50 ms; three robots in one
  12-byte packet every 100 ms is 50 % of the link.

Parts:
- `Pacer`: a model of the wire. The next write's slot on an ideal grid is when the wire is
  free; a write may go up to `lead` before its slot (`default_lead`). While busy the slot may
  lag the clock by `burst_frames - 1` frames, so a late tick is made up (the long-run rate
  stays exactly 240 B/s) but a stall never turns into a burst; after idle time the slot is
  now. Over any window of W seconds at most 240*(W + lead) bytes plus burst_frames frames are
  written.
- `LinkScheduler`: latest command wins per robot. Changed commands go first, oldest change
  first (so a robot whose command changes with every image cannot be passed over for good),
  unless that would make a live robot's next triple miss its deadline (an earliest-deadline-
  first test over the next slots). Deadlines are planned against the timing actually seen: a
  robot must get a triple within `max_gap` and always within its 100 ms less what the caller's
  timing adds (measured over the last writes and polls: a loaded machine, a lockstep clock).
  With thesis frames the link is always full: when nothing changed, the least recently
  refreshed robot is repeated. With packets the decision is one triple at a time: a triple
  written while the packet on the air is still going out extends it (no new preamble; the
  receivers cannot tell it from a packet planned whole), so a change goes out within one or
  two triple times; a refresh goes only when it cannot wait for a later poll, and the link is
  left free otherwise. A command older than `max_age` is no longer repeated: the robot gets
  `stop_frames` stop triples (5, 0), then silence. The global stop (/soccer/stop) sends stop
  triples to every robot and no motion until released.
"""
from __future__ import annotations

import math
from collections import deque
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field

from soccer_msgs_py import rf_protocol as rf
from soccer_msgs_py.rf_protocol import FrameFormat

STOP_CMD = (rf.STOP_WAY, 0)  # thesis Figure 4.10: way 5 is stop
# INTERFACES.md: a good triple runs a robot for 100 ms.
ROBOT_TIMEOUT_S = rf.TIMEOUT_S
_EPS = 1e-6  # seconds: float slack when comparing planned times
# Writes whose lateness against their slots sets the planning margin (about 5 s of packets).
LATE_WINDOW = 200
# Planned refreshes stay at least this far inside max_gap even on exact ticks, so that a
# triple never lands on the very instant a robot's 100 ms run out.
MIN_MARGIN_S = rf.BYTE_TIME_S
# The default longest planned time between two triples to one robot: 10 ms inside the robots'
# 100 ms, on top of the measured margin, for a timer hiccup nobody measured yet (in
# soccer-match at load 4-9, 0.1 let one gap reach 102.5 ms; 0.09 kept all under 85 ms). On
# the virtual-clock benchmark it costs nothing on ideal ticks (packets are on a 12.5 ms grid).
DEFAULT_MAX_GAP_S = 0.09


def validate(robot: int, data: Sequence[int] | bytes, robot_ids: Iterable[int]) -> str | None:
    """Why a command cannot go on the air, or None if it can (INTERFACES.md, Strategy)."""
    if robot not in set(robot_ids):
        return f'robot {robot} is not one of robot_ids {sorted(set(robot_ids))}'
    if len(data) != 2:
        return f'command for robot {robot} must be [way, power], got {len(data)} values'
    way, power = int(data[0]), int(data[1])
    if not rf.valid_way(way):
        return f'command for robot {robot}: way must be 1..9, got {way}'
    if not rf.valid_power(power):
        return f'command for robot {robot}: power must be 0..{rf.MAX_POWER}, got {power}'
    return None


class Pacer:
    """The wire: packets go out no faster than the baud rate, whatever the port."""

    def __init__(self, baud: int = rf.BAUD, burst_frames: int = 2, lead: float = 0.0,
                 frame_bytes: int = rf.FRAME_BYTES) -> None:
        if baud <= 0:
            raise ValueError(f'baud must be positive, got {baud}')
        if burst_frames < 1:
            raise ValueError(f'burst_frames must be at least 1, got {burst_frames}')
        self.bit_time = 1.0 / baud
        self.byte_time = 10.0 * self.bit_time  # 8N1: start + 8 data + stop bits
        self.frame_time = frame_bytes * self.byte_time
        self.frame_bytes = frame_bytes
        self.burst_frames = burst_frames
        if not 0.0 <= lead < self.frame_time:
            raise ValueError(f'lead must be in [0, one frame time), got {lead}')
        # A packet whose slot comes within `lead` of now goes now: the caller's ticks then
        # round the slots to the nearest tick, not always the next one.
        self.lead = lead
        self._free: float | None = None       # the next slot: when the wire is free (grid)
        self._uart_free = -math.inf           # when a real UART would have sent all we wrote
        self._last_now = -math.inf
        self._idle = True                     # nothing to send at the last look

    def reset(self, now: float) -> None:
        """Start afresh (new connection, clock jumped back): the wire is free now."""
        self._free = now
        self._uart_free = -math.inf
        self._last_now = now
        self._idle = True

    def _sync(self, now: float) -> None:
        if self._free is None or now < self._last_now - _EPS:
            self.reset(now)
        self._last_now = max(self._last_now, now)
        # While busy the slot may lag the clock by a short burst (late ticks are made up);
        # time spent idle is not saved at all.
        lag = 0.0 if self._idle else (self.burst_frames - 1) * self.frame_time
        self._free = max(self._free, now - lag)

    def ready(self, now: float) -> bool:
        """Whether a packet may be written now (up to `lead` before its slot)."""
        self._sync(now)
        return now >= self._free - self.lead - _EPS

    def next_slot(self, now: float) -> float:
        """The next packet's slot on the ideal grid, which late or early ticks do not move
        (planning uses it, so jitter does not)."""
        self._sync(now)
        return self._free

    @property
    def uart_free(self) -> float:
        """When a real UART will have sent all that was written."""
        return self._uart_free

    def next_start(self, now: float) -> float:
        """When the first byte of a packet written now leaves a real UART."""
        return max(now, self._uart_free)

    def consume(self, now: float, nbytes: int | None = None) -> float:
        """Spends the wire time of one packet (a frame by default); returns its start."""
        self._sync(now)
        t = (self.frame_bytes if nbytes is None else nbytes) * self.byte_time
        start = self.next_start(now)
        self._free += t
        self._uart_free = start + t
        self._idle = False
        return start

    def idle(self, now: float) -> None:
        """Nothing to send now: no time is saved for a burst later."""
        self._sync(now)
        self._idle = True
        self._free = max(self._free, now)


@dataclass(frozen=True)
class SentFrame:
    """One robot's triple as it went on the air (a thesis frame, or one triple of a packet)."""
    robot: int
    way: int
    power: int
    data: bytes             # the bytes written for it (with the preamble if it opened a packet)
    start: float            # its first byte written on the wire (UART model)
    slot: float             # its packet's slot on the pacer's grid
    end: float              # its own last byte on the wire: when the robot applies it
    index: int              # its place in the packet (0 = first)
    kind: str               # 'change', 'repeat' or 'stop'
    age: float | None       # for a change: end - arrival of the command (its command age)
    gap: float | None       # end - end of this robot's previous triple, while it was live


@dataclass(frozen=True)
class SentPacket:
    """Bytes to write: a preamble and a triple, or (`continues`) one more triple of the packet
    still on the air."""
    data: bytes
    start: float            # first byte on the wire (UART model)
    slot: float             # its slot on the pacer's grid
    frames: tuple[SentFrame, ...]
    continues: bool = False


@dataclass
class RobotState:
    cmd: tuple[int, int] | None = None     # latest valid command (way, power)
    t_cmd: float = -math.inf               # arrival of the latest command message
    t_value: float = -math.inf             # arrival of what it should get now (for its age)
    t_dirty: float | None = None           # since when what it should get differs from on_air
    live: bool = False                     # a fresh command and no global stop
    stops_left: int = 0                    # stop triples still to send (expired / global stop)
    on_air: tuple[int, int] | None = None  # the last triple sent to it
    t_start: float | None = None           # start of the packet of its last triple
    t_end: float | None = None             # end of its last triple (UART model)
    t_slot: float | None = None            # end of its last triple on the grid (for deadlines)
    chain: bool = False                    # the last triple was sent while live (for gaps)


@dataclass
class WindowStats:
    """What happened since the last `LinkScheduler.take_stats`."""
    t0: float
    packets: int = 0
    frames: int = 0         # triples
    bytes: int = 0
    changes: int = 0
    stops: int = 0
    rejects: int = 0
    gaps: dict[int, list[float]] = field(default_factory=dict)
    ages: dict[int, list[float]] = field(default_factory=dict)


class LinkScheduler:
    """Decides, at each poll, which packets the link carries now (see the module docstring)."""

    def __init__(self, robot_ids: Iterable[int] = (0, 1, 2), baud: int = rf.BAUD,
                 max_age: float = 0.15, max_gap: float = DEFAULT_MAX_GAP_S, stop_frames: int = 3,
                 burst_frames: int = 2, lead: float = 0.0,
                 frame_format: FrameFormat | str = FrameFormat.THESIS,
                 tick: float | None = None) -> None:
        ids = sorted({int(r) for r in robot_ids})
        if not ids:
            raise ValueError('robot_ids must name at least one robot')
        for r in ids:
            if not rf.valid_robot(r):
                raise ValueError(f'robot id {r} has no RF address (0..{rf.MAX_ROBOTS - 1})')
        if max_age <= 0:
            raise ValueError(f'max_age must be positive, got {max_age}')
        if stop_frames < 1:
            raise ValueError(f'stop_frames must be at least 1, got {stop_frames}')
        self.format = FrameFormat(frame_format)
        self.max_triples = self.format.max_triples
        self.pacer = Pacer(baud, burst_frames, lead)
        if max_gap < self.pacer.frame_time:
            raise ValueError(f'max_gap {max_gap} s is shorter than one frame')
        # The caller's timer period: with packets, the next chance to send after waiting.
        self.tick = tick if tick is not None else (
            rf.FRAME_TIME_S if self.format is FrameFormat.THESIS else rf.TRIPLE_TIME_S)
        if self.tick <= 0:
            raise ValueError(f'tick must be positive, got {self.tick}')
        self._open = 0             # triples in the packet on the air (0: none)
        self.robot_ids = tuple(ids)
        self.max_age = max_age
        self.max_gap = max_gap
        self.stop_frames = stop_frames
        self.stopped = False
        self.robots = {r: RobotState() for r in ids}
        self.rejects = 0
        self.total_frames = 0
        self.total_packets = 0
        self._stats = WindowStats(t0=-math.inf)
        self._late: deque[float] = deque(maxlen=LATE_WINDOW)  # write time - slot
        self._poll_dts: deque[float] = deque(maxlen=LATE_WINDOW)  # between polls
        self._last_poll: float | None = None
        self._margin = MIN_MARGIN_S
        self._tick_excess = 0.0

    def _bytes_time(self, nbytes: int) -> float:
        return nbytes * self.pacer.byte_time

    def _packet_time(self, triples: int) -> float:
        return self._bytes_time(rf.packet_bytes(triples))

    @property
    def tick_excess(self) -> float:
        """How much later than `tick` after the previous one the caller's polls have come
        (recent worst case): a late timer, a loaded machine, a clock moving in steps."""
        return self._tick_excess

    @property
    def margin(self) -> float:
        """How much later than planned a triple may reach a receiver: the spread of the
        writes' lateness against their slots (a receiver sees the writes, not the grid)."""
        return self._margin

    @property
    def plan_gap(self) -> float:
        """The gap between two triples to one robot that planning allows (grid time)."""
        return max(self.pacer.frame_time, self.max_gap - self.margin)

    # --- inputs ------------------------------------------------------------------------------
    def command(self, robot: int, data: Sequence[int] | bytes, now: float) -> str | None:
        """A command message arrived. Returns None, or why it was rejected (never sent)."""
        why = validate(robot, data, self.robot_ids)
        if why is not None:
            self.rejects += 1
            self._stats.rejects += 1
            return why
        self._update(now)
        st = self.robots[robot]
        cmd = (int(data[0]), int(data[1]))
        if cmd != st.cmd or not st.live:
            st.t_value = now
            _mark(st, now)
        st.cmd, st.t_cmd = cmd, now
        self._update(now)
        return None

    def set_stop(self, flag: bool, now: float) -> None:
        """/soccer/stop: true sends stop triples to every robot and holds motion until false."""
        flag = bool(flag)
        if flag == self.stopped:
            return
        self._update(now)
        self.stopped = flag
        for st in self.robots.values():
            st.t_value = now
            _mark(st, now)
            if flag:
                st.stops_left = self.stop_frames
        self._update(now)

    def stop_all(self, now: float) -> None:
        """Every robot is to get stop triples now (the bridge shutting down), whatever it
        was doing; commands that arrive later count again."""
        self._update(now)
        for st in self.robots.values():
            st.cmd, st.live, st.chain = None, False, False
            st.stops_left = self.stop_frames
            st.t_value = now
            _mark(st, now)

    def link_reset(self, now: float) -> None:
        """The port was reopened: nothing is known to be on the air; pacing starts afresh."""
        self.pacer.reset(now)
        self._late.clear()
        self._margin = MIN_MARGIN_S
        self._open = 0
        for st in self.robots.values():
            st.on_air, st.t_start, st.t_end, st.t_slot, st.chain = None, None, None, None, False
            st.t_value, st.t_dirty = now, now
            st.stops_left = self.stop_frames if self.stopped else 0
        self._update(now)

    # --- output ------------------------------------------------------------------------------
    def poll(self, now: float) -> list[SentFrame]:
        """`poll_packets`, as the triples they carry, in order."""
        return [f for p in self.poll_packets(now) for f in p.frames]

    def poll_packets(self, now: float) -> list[SentPacket]:
        """The packets to write now: call on every tick of the caller's timer (usually zero
        or one; two after a late tick). Calling only on ticks keeps the writes on the pacer's
        grid (a packet's slot rounded to the nearest tick)."""
        self._update(now)
        if self._last_poll is not None and now > self._last_poll:
            self._poll_dts.append(now - self._last_poll)
            self._tick_excess = max(0.0, max(self._poll_dts) - self.tick)
        self._last_poll = now
        out: list[SentPacket] = []
        while self.pacer.ready(now):
            s0 = self.pacer.next_slot(now)
            if self.max_triples == 1:
                r, cont = self._choose(s0), False
            else:
                cont = self._can_continue(now, s0)
                r = self._choose_triple(now, cont)
            if r is None:
                self.pacer.idle(now)
                break
            out.append(self._send(r, now, s0, cont))
        return out

    def pending(self, now: float) -> bool:
        """Whether any robot is to get triples (live, or stop triples left)."""
        self._update(now)
        return any(st.live or st.stops_left > 0 for st in self.robots.values())

    def take_stats(self, now: float) -> WindowStats:
        s, self._stats = self._stats, WindowStats(t0=now)
        return s

    # --- internals ---------------------------------------------------------------------------
    def _update(self, now: float) -> None:
        for st in self.robots.values():
            # A command "from the future" means the clock went back (a simulation restarted):
            # it is not fresh.
            live = (st.cmd is not None and not self.stopped
                    and -_EPS <= now - st.t_cmd <= self.max_age)
            if st.live and not live:
                st.chain = False
                if not self.stopped:
                    # Expired: stop triples from the moment it expired, if it was ever sent.
                    t = st.t_cmd + self.max_age
                    st.t_value = t
                    _mark(st, t)
                    st.stops_left = self.stop_frames if st.on_air is not None else 0
            elif live and not st.live:
                st.stops_left = 0
                st.t_value = max(st.t_value, st.t_cmd)  # live again: a change from then
                _mark(st, st.t_value)
            st.live = live

    def _target(self, st: RobotState) -> tuple[int, int] | None:
        if st.live:
            return st.cmd
        return STOP_CMD if st.stops_left > 0 else None

    def _deadlines(self) -> dict[int, float]:
        """Grid time by which each live robot's next triple must end. A robot that has not
        had a triple since it became live counts from when it did."""
        gap = self.plan_gap
        out = {}
        for r, st in self.robots.items():
            if not st.live:
                continue
            if st.chain and st.t_slot is not None:
                out[r] = st.t_slot + gap
            elif st.t_dirty is not None:
                out[r] = st.t_dirty + gap
        return out

    def _queues(self) -> tuple[list[int], list[int]]:
        """(changed robots, oldest change first; robots to repeat, least recent first)."""
        changes, repeats = [], []
        for r, st in self.robots.items():
            target = self._target(st)
            if target is None:
                continue
            if target != st.on_air:
                changes.append((st.t_dirty if st.t_dirty is not None else -math.inf, r))
            else:
                st.t_dirty = None  # changed and changed back before it went out
                repeats.append((st.t_slot if st.t_slot is not None else -math.inf, r))
        return [r for _, r in sorted(changes)], [r for _, r in sorted(repeats)]

    def _choose(self, s0: float) -> int | None:
        """Thesis frames: the robot for the frame in slot s0 (the link is kept full)."""
        T = self.pacer.frame_time
        deadlines = self._deadlines()
        changes, repeats = self._queues()
        for r in changes + repeats:
            if _feasible([d for q, d in deadlines.items() if q != r], s0 + 2 * T, T):
                return r
        if deadlines:
            return min(deadlines, key=lambda q: (deadlines[q], q))
        pool = changes + repeats
        return pool[0] if pool else None

    def _can_continue(self, now: float, s0: float) -> bool:
        """Whether a triple written now extends the packet on the air: the packet has room
        and the UART is still sending it (no idle line in between, which would let a radio's
        data slicer drift; a bit time of mark in between is nothing to it)."""
        return (0 < self._open < self.max_triples
                and self.pacer.uart_free >= now - self.pacer.bit_time)

    def _future_ok(self, deadlines: list[float], t: float, in_packet: int,
                   poll: float) -> bool:
        """Can robots with these deadlines each get a triple, earliest deadline first, after
        the UART is free at t with a packet of `in_packet` triples open (0: none), when the
        next write can happen at `poll`? Later polls are taken at their worst: a triple may be
        written `lead` before the UART is free, and the first poll after that comes within a
        tick plus the lateness the caller's ticks have shown."""
        K = self.max_triples
        step = self.tick + self.tick_excess
        lead = self.pacer.lead
        triple, opening = self._bytes_time(rf.TRIPLE_BYTES), self._packet_time(1)
        for d in sorted(deadlines):
            x = t - lead
            if x > poll + _EPS:
                poll = x + step
            start = max(t, poll)
            if start > t + self.pacer.bit_time or not 0 < in_packet < K:
                t, in_packet = start + opening, 1   # the line went idle: a new preamble
            else:
                t, in_packet = start + triple, in_packet + 1
            if t > d + _EPS:
                return False
        return True

    def _choose_triple(self, now: float, cont: bool) -> int | None:
        """Packets, one triple at a time: the robot for the triple written now (continuing
        the packet on the air when `cont`), or None to leave the link free. Planned on the
        times the triples reach the robots (the UART model: what a socket's reader sees too),
        with the next chance after waiting as late as the caller's ticks have come."""
        gap = min(self.max_gap, ROBOT_TIMEOUT_S - MIN_MARGIN_S)
        deadlines = {r: st.t_end + gap if st.chain and st.t_end is not None
                     else (st.t_dirty if st.t_dirty is not None else now) + gap
                     for r, st in self.robots.items() if st.live}
        changes, repeats = self._queues()
        # Stop triples still to repeat go like changes: a robot past max_age gets them soon.
        changes += [r for r in repeats if not self.robots[r].live]
        n = self._open + 1 if cont else 1
        start = self.pacer.next_start(now)
        end = start + (self._bytes_time(rf.TRIPLE_BYTES) if cont else self._packet_time(1))

        for r in changes:
            if self._future_ok([d for q, d in deadlines.items() if q != r], end, n, now):
                return r
        if not deadlines:
            return changes[0] if changes else None
        # Earliest deadline first when no change can go without a robot missing its refresh
        # (or all are late: a stall), or when a refresh cannot wait for a later poll.
        # Otherwise the link is left free, so that the next change goes at once.
        first = min(deadlines, key=lambda q: (deadlines[q], q))
        waiting_ok = self._future_ok(list(deadlines.values()), start, n - 1,
                                     now + self.tick + self.tick_excess)
        if changes or not waiting_ok:
            return first
        return None

    def _send(self, r: int, now: float, s0: float, cont: bool) -> SentPacket:
        st = self.robots[r]
        target = self._target(st)
        assert target is not None
        data = rf.encode(r, *target)
        if cont:
            data = data[rf.PREAMBLE_MIN:]  # the packet on the air goes on with this triple
        start = self.pacer.consume(now, len(data))
        self._late.append(now - s0)
        self._margin = max(MIN_MARGIN_S, max(self._late) - min(self._late))
        off = self._bytes_time(len(data))
        end, end_slot = start + off, s0 + off
        index = self._open if cont else 0
        self._open = index + 1
        change = target != st.on_air
        kind = 'stop' if not st.live else ('change' if change else 'repeat')
        age = end - st.t_value if change and st.live else None
        gap = end - st.t_end if (st.live and st.chain and st.t_end is not None) else None
        if not st.live:
            st.stops_left -= 1
        st.on_air, st.t_start, st.t_end, st.t_slot = target, start, end, end_slot
        st.chain, st.t_dirty = st.live, None
        frame = SentFrame(r, target[0], target[1], data, start, s0, end, index, kind, age, gap)
        w = self._stats
        w.frames += 1
        w.packets += not cont
        w.bytes += len(data)
        w.changes += kind == 'change'
        w.stops += kind == 'stop'
        if gap is not None:
            w.gaps.setdefault(r, []).append(gap)
        if age is not None:
            w.ages.setdefault(r, []).append(age)
        self.total_frames += 1
        self.total_packets += not cont
        return SentPacket(data, start, s0, (frame,), cont)


def default_lead(frame_format: FrameFormat | str, tick: float) -> float:
    """How early before its slot a write may go. Thesis frames: half a tick, so ticks round
    slots to the nearest one. Packets: a whole tick (at most one triple time), so the next
    triple is in the UART before the one on the air ends and the packet goes on unbroken."""
    if FrameFormat(frame_format) is FrameFormat.THESIS:
        return min(tick / 2.0, rf.FRAME_TIME_S / 2.0)
    return min(tick, rf.TRIPLE_TIME_S)


def _mark(st: RobotState, t: float) -> None:
    """What the robot should get differs from what it has since t (unless it already did)."""
    if st.t_dirty is None:
        st.t_dirty = t


def _feasible(deadlines: list[float], first: float, slot: float) -> bool:
    """Can every deadline be met by one frame each in slots starting at `first` (EDF)?"""
    return all(first + i * slot <= d + _EPS for i, d in enumerate(sorted(deadlines)))


def percentile(values: Sequence[float], q: float) -> float:
    """The q-th percentile (0..100) by linear interpolation; NaN for no values."""
    if not values:
        return math.nan
    v = sorted(values)
    k = (len(v) - 1) * q / 100.0
    lo, hi = math.floor(k), math.ceil(k)
    return v[lo] + (v[hi] - v[lo]) * (k - lo)
