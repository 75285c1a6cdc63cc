"""The RF link scheduler: which robot's frame goes on the 2400-baud wire next, and when.

Pure Python, no rclpy: the caller passes the time (seconds on any monotonic clock, the node's
ROS clock in the node) to every call, so it runs the same on wall time, simulated time and in
a benchmark's virtual time.

The limit (thesis 2.3, 4.3.1; INTERFACES.md, RF link): 8N1 at 2400 baud is 240 bytes/s, a
frame (UUU + address, way, power) is 6 bytes = 25 ms, so 40 frames/s for all robots together;
a robot stops 100 ms after its last good frame.

Two parts:
- `Pacer`: a model of the wire as a credit of bytes that grows at the baud rate (10 bits per
  byte). A frame may be written when a frame's worth of credit is there. Credit saved while
  busy is capped at `burst_frames` frames, so a late timer tick is made up (the long-run rate
  stays exactly 240/s) but a stall never turns into a burst; credit is not saved while idle
  beyond one frame. A frame may go up to `lead` seconds before its credit is complete (half
  the caller's tick, so ticks round to the nearest one). Over any window of W seconds at most
  240*(W + lead) + 6*burst_frames bytes are written; a real UART never holds more than
  burst_frames frames.
- `LinkScheduler`: latest command wins per robot. A changed command goes first (oldest change
  first) unless sending it would make another robot miss its refresh deadline (earliest
  deadline first test over the next slots); otherwise the least recently refreshed robot is
  repeated, so the link is always full while commands flow. A command older than `max_age` is
  no longer repeated: the robot gets `stop_frames` stop frames (5, 0), then silence. The
  global stop (/soccer/stop) sends stop frames to every robot and no motion until released.
"""
from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field

from soccer_msgs_py import rf_protocol as rf

STOP_CMD = (rf.STOP_WAY, 0)  # thesis Figure 4.10: way 5 is stop
# INTERFACES.md: a good frame runs a robot for 100 ms.
ROBOT_TIMEOUT_S = rf.TIMEOUT_S
_EPS = 1e-6  # seconds: float slack when comparing planned times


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
    """Credit of wire time: frames go out no faster than the baud rate, whatever the port."""

    def __init__(self, baud: int = rf.BAUD, burst_frames: int = 2, lead: float = 0.0,
                 frame_bytes: int = rf.FRAME_BYTES) -> None:
        if baud <= 0:
            raise ValueError(f'baud must be positive, got {baud}')
        if burst_frames < 1:
            raise ValueError(f'burst_frames must be at least 1, got {burst_frames}')
        self.byte_time = 10.0 / baud          # 8N1: start + 8 data + stop bits
        self.frame_time = frame_bytes * self.byte_time
        self.frame_bytes = frame_bytes
        self.burst_frames = burst_frames
        if not 0.0 <= lead < self.frame_time:
            raise ValueError(f'lead must be in [0, one frame time), got {lead}')
        # A frame whose credit completes within `lead` of now goes now: the caller's ticks
        # then round the credit's due times to the nearest tick, not always the next one.
        self.lead = lead
        self._spent: float | None = None      # the credit pointer: credit = now - _spent
        self._uart_free = -math.inf           # when a real UART would have sent all we wrote
        self._last_now = -math.inf
        self._idle = True                     # nothing to send at the last look

    def reset(self, now: float) -> None:
        """Start afresh (new connection, clock jumped back): one frame of credit."""
        self._spent = now - self.frame_time
        self._uart_free = -math.inf
        self._last_now = now
        self._idle = True

    def _sync(self, now: float) -> None:
        if self._spent is None or now < self._last_now - _EPS:
            self.reset(now)
        self._last_now = max(self._last_now, now)
        # Cap the saved credit: a stall is not made up by more than a short burst, and time
        # spent idle is not saved at all beyond the one frame that may go at once.
        frames = 1 if self._idle else self.burst_frames
        self._spent = max(self._spent, now - frames * self.frame_time)

    def ready(self, now: float) -> bool:
        """Whether a frame may be written now (up to `lead` before its credit completes)."""
        self._sync(now)
        return now - self._spent >= self.frame_time - self.lead - _EPS

    def next_slot(self, now: float) -> float:
        """When the next frame's credit completes: its slot on the ideal 25 ms grid, which
        late or early ticks do not move (planning uses it, so jitter does not)."""
        self._sync(now)
        return self._spent + self.frame_time

    def next_start(self, now: float) -> float:
        """When the first byte of a frame written now leaves a real UART."""
        return max(now, self._uart_free)

    def consume(self, now: float) -> float:
        """Spends one frame of credit; returns the frame's start on the wire."""
        self._sync(now)
        start = self.next_start(now)
        self._spent += self.frame_time
        self._uart_free = start + self.frame_time
        self._idle = False
        return start

    def idle(self, now: float) -> None:
        """Nothing to send now: keep no more than one frame of credit (no burst after idle)."""
        self._sync(now)
        self._idle = True
        self._spent = max(self._spent, now - self.frame_time)


@dataclass(frozen=True)
class SentFrame:
    robot: int
    way: int
    power: int
    data: bytes
    start: float            # first byte on the wire (UART model)
    slot: float             # its slot on the pacer's grid (what the deadlines plan with)
    kind: str               # 'change', 'repeat' or 'stop'
    age: float | None       # for a change: start - arrival of the command (its command age)
    gap: float | None       # start - start of this robot's previous frame, while it was live


@dataclass
class RobotState:
    cmd: tuple[int, int] | None = None     # latest valid command (way, power)
    t_cmd: float = -math.inf               # arrival of the latest command message
    t_change: float = -math.inf            # since when what it should get differs from on_air
    live: bool = False                     # a fresh command and no global stop
    stops_left: int = 0                    # stop frames still to send (expired / global stop)
    on_air: tuple[int, int] | None = None  # the last frame sent to it
    t_start: float | None = None           # start of its last frame
    t_slot: float | None = None            # grid slot of its last frame
    chain: bool = False                    # the last frame was sent while live (for gaps)


@dataclass
class WindowStats:
    """What happened since the last `LinkScheduler.take_stats`."""
    t0: float
    frames: int = 0
    bytes: int = 0
    changes: int = 0
    stops: int = 0
    rejects: int = 0
    gaps: dict[int, list[float]] = field(default_factory=dict)
    ages: dict[int, list[float]] = field(default_factory=dict)


class LinkScheduler:
    """Decides, at each poll, which frames the link carries now (see the module docstring)."""

    def __init__(self, robot_ids: Iterable[int] = (0, 1, 2), baud: int = rf.BAUD,
                 max_age: float = 0.15, max_gap: float = ROBOT_TIMEOUT_S, stop_frames: int = 3,
                 burst_frames: int = 2, lead: float = 0.0) -> None:
        ids = sorted(set(int(r) for r in robot_ids))
        if not ids:
            raise ValueError('robot_ids must name at least one robot')
        for r in ids:
            if not rf.valid_robot(r):
                raise ValueError(f'robot id {r} has no RF address (0..{rf.MAX_ROBOTS - 1})')
        if max_age <= 0:
            raise ValueError(f'max_age must be positive, got {max_age}')
        if stop_frames < 1:
            raise ValueError(f'stop_frames must be at least 1, got {stop_frames}')
        self.pacer = Pacer(baud, burst_frames, lead)
        if max_gap < self.pacer.frame_time:
            raise ValueError(f'max_gap {max_gap} s is shorter than one frame')
        self.robot_ids = tuple(ids)
        self.max_age = max_age
        self.max_gap = max_gap
        self.stop_frames = stop_frames
        self.stopped = False
        self.robots = {r: RobotState() for r in ids}
        self.rejects = 0
        self.total_frames = 0
        self._stats = WindowStats(t0=-math.inf)
        self._last_tick: float | None = None
        self._tick_dts: list[float] = []     # recent intervals between the caller's ticks

    @property
    def effective_max_gap(self) -> float:
        """max_gap less what coarse ticks add: frames written in one tick reach a receiver
        together, so when the clock moves in steps longer than a frame (a lockstep simulator
        stepping 40 ms), arrival gaps can exceed the planned ones by the difference."""
        if not self._tick_dts:
            return self.max_gap
        dts = sorted(self._tick_dts)
        quantum = dts[len(dts) // 2]
        T = self.pacer.frame_time
        if quantum <= 1.25 * T:
            return self.max_gap  # ticks of about a frame: ordinary timer jitter, no steps
        return max(T, self.max_gap - (quantum - T))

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
            st.t_change = now
        st.cmd, st.t_cmd = cmd, now
        self._update(now)
        return None

    def set_stop(self, flag: bool, now: float) -> None:
        """/soccer/stop: true sends stop frames to every robot and holds motion until false."""
        flag = bool(flag)
        if flag == self.stopped:
            return
        self._update(now)
        self.stopped = flag
        for st in self.robots.values():
            st.t_change = now
            if flag:
                st.stops_left = self.stop_frames
        self._update(now)

    def link_reset(self, now: float) -> None:
        """The port was reopened: nothing is known to be on the air; pacing starts afresh."""
        self.pacer.reset(now)
        for st in self.robots.values():
            st.on_air, st.t_start, st.t_slot, st.chain = None, None, None, False
            st.t_change = now
            st.stops_left = self.stop_frames if self.stopped else 0
        self._update(now)

    # --- output ------------------------------------------------------------------------------
    def poll(self, now: float) -> list[SentFrame]:
        """The frames to write now: call on every tick of the caller's timer (usually zero or
        one frame; two after a late tick). Calling only on ticks keeps the writes on the
        pacer's grid (a frame's slot rounded to the nearest tick)."""
        self._update(now)
        if self._last_tick is not None and now > self._last_tick:
            self._tick_dts = (self._tick_dts + [now - self._last_tick])[-16:]
        self._last_tick = now
        out: list[SentFrame] = []
        while self.pacer.ready(now):
            r = self._choose(self.pacer.next_slot(now))
            if r is None:
                self.pacer.idle(now)
                break
            out.append(self._send(r, now))
        return out

    def pending(self, now: float) -> bool:
        """Whether any robot is to get frames (live, or stop frames left)."""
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
                    # Expired: stop frames from the moment it expired, if it was ever sent.
                    st.t_change = st.t_cmd + self.max_age
                    st.stops_left = self.stop_frames if st.on_air is not None else 0
            elif live and not st.live:
                st.stops_left = 0
                st.t_change = max(st.t_change, st.t_cmd)  # live again: a change from then
            st.live = live

    def _target(self, st: RobotState) -> tuple[int, int] | None:
        if st.live:
            return st.cmd
        return STOP_CMD if st.stops_left > 0 else None

    def _choose(self, s0: float) -> int | None:
        T = self.pacer.frame_time
        gap = self.effective_max_gap
        deadlines = {r: st.t_slot + gap for r, st in self.robots.items()
                     if st.live and st.t_slot is not None and st.chain}
        changes, repeats = [], []
        for r, st in self.robots.items():
            target = self._target(st)
            if target is None:
                continue
            if target != st.on_air:
                changes.append((st.t_change, r))
            else:
                repeats.append((st.t_start if st.t_start is not None else -math.inf, r))
        for _, r in sorted(changes) + sorted(repeats):
            if _feasible([d for q, d in deadlines.items() if q != r], s0 + T, T):
                return r
        if deadlines:
            return min(deadlines, key=lambda q: (deadlines[q], q))
        pool = sorted(changes) + sorted(repeats)
        return pool[0][1] if pool else None

    def _send(self, r: int, now: float) -> SentFrame:
        st = self.robots[r]
        target = self._target(st)
        assert target is not None
        slot = self.pacer.next_slot(now)
        start = self.pacer.consume(now)
        change = target != st.on_air
        kind = 'stop' if not st.live else ('change' if change else 'repeat')
        age = start - st.t_change if change else None
        gap = start - st.t_start if (st.live and st.chain and st.t_start is not None) else None
        if not st.live:
            st.stops_left -= 1
        st.on_air, st.t_start, st.t_slot, st.chain = target, start, slot, st.live
        data = rf.encode(r, *target)
        self.total_frames += 1
        w = self._stats
        w.frames += 1
        w.bytes += len(data)
        w.changes += kind == 'change'
        w.stops += kind == 'stop'
        if gap is not None:
            w.gaps.setdefault(r, []).append(gap)
        if age is not None and st.live:
            w.ages.setdefault(r, []).append(age)
        return SentFrame(r, target[0], target[1], data, start, slot, kind, age, gap)


def _feasible(deadlines: list[float], first: float, slot: float) -> bool:
    """Can every deadline be met by one frame each in slots starting at `first` (EDF)?"""
    for i, d in enumerate(sorted(deadlines)):
        if first + i * slot > d + _EPS:
            return False
    return True


def percentile(values: Sequence[float], q: float) -> float:
    """The q-th percentile (0..100) by linear interpolation; NaN for no values."""
    if not values:
        return math.nan
    v = sorted(values)
    k = (len(v) - 1) * q / 100.0
    lo, hi = math.floor(k), math.ceil(k)
    return v[lo] + (v[hi] - v[lo]) * (k - lo)
