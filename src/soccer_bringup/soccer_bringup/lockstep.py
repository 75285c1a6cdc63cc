"""The in-process lockstep runner: the real nodes in one process, on one executor.

    from soccer_bringup.config import MatchConfig
    from soccer_bringup.lockstep import run_match
    summary = run_match(MatchConfig(duration=60, seed=1, opponent='idle'))

The simulator node runs with `lockstep:=true`: it only moves when `step_frame()` is called
(40 ms of play: /clock, image, camera_info, ground truth, score). After each step the runner
spins the executor until the stack has answered that image: the strategy's /strategy/status
with the image's stamp (the stamp of what it acted on) has arrived, and the RF bridge has had
its timer run on the new time; only then is the next frame simulated. So a slow machine plays
the same match as a fast one, just slower, and a seeded run repeats. Within a frame, time stops
at every instant a sim-time timer of the stack is due (the bridge's tick: 12.5 ms with
packets, 25 ms with thesis frames) and the stack settles there, so the bridge polls its
scheduler on its own grid and the simulator's receiver (soccer_sim.rf_receiver.VirtualLine)
puts each write on the wire at the time it was made: the link the real node has.

The nodes' ROS clocks are set by the runner itself, to the simulator's time after each slice
(what their TimeSource does on each /clock message), instead of through /clock: four /clock
messages a frame taken by four nodes were 16 of the 45 executor dispatches of a frame. The
simulator still publishes /clock while a recorder or another tool listens.

Two stacks (`opponent='stack'`, issue 15): the second plays yellow, a second set of the same
node classes in the namespace /yellow (soccer_bringup.teams), the simulator's yellow robots on
their own RF port; each frame waits for both strategies. `opponent='stack:DIR'`: the second
stack is another checkout's programs, run as processes (soccer_bringup.external) on /clock.

The summary (`summary.MatchSummary`) has the keys of `soccer-match`'s (score, goals, duration,
frames, dropped, compute_latency, record, ...) plus the free balls and the wall time in each
node's callbacks; with two stacks also `yellow` (the yellow stack's frames, dropped images and
compute latency), `home_team`, `score_by_colour` and `teams`.
"""
from __future__ import annotations

import contextlib
import math
import time
from collections.abc import Callable
from typing import Any

from rclpy.clock import ClockType
from rclpy.time import Time

from soccer_msgs_py import topics
from soccer_msgs_py.camera import FRAME_PERIOD_S
from soccer_msgs_py.topics import NodeName
from soccer_msgs_py.types import Team

from .config import (
    SUMMARY_LABELS,
    ExecutorKind,
    MatchConfig,
    free_domain,
    free_tcp_port,
    node_parameters,
    release_domain,
    stack_parameters,
    summary_teams,
)
from .stats import latency_figures
from .stuck import StuckMeter
from .summary import MatchSummary
from .teams import (
    STACK_NODES,
    ColourScore,
    OpponentKind,
    child_label,
    observer_ros_args,
    stack_ros_args,
)

RF_SYNC_TIMEOUT_S = 0.2  # wall seconds to wait for the bridge's bytes in the receiver
HANDSHAKE_DRAIN_S = 0.2  # wall seconds for late answers to a repeated kick-off image


class CallbackTimer:
    """Wall time spent in each node's callbacks (wraps them; cheap: two perf_counter calls)."""

    def __init__(self) -> None:
        self.seconds: dict[str, float] = {}
        self.calls: dict[str, int] = {}
        self.total_calls = 0
        self._wrapped: set[int] = set()

    def wrap_node(self, label: str, node: Any) -> None:
        """Wraps the node's callbacks not wrapped yet (call again for entities added later)."""
        self.seconds.setdefault(label, 0.0)
        self.calls.setdefault(label, 0)
        for ent in list(node.subscriptions) + list(node.timers):
            if id(ent) not in self._wrapped:
                self._wrapped.add(id(ent))
                ent.callback = self._wrap(label, ent.callback)

    def _wrap(self, label: str, fn: Callable) -> Callable:
        clock = time.perf_counter

        def timed(*args: Any) -> Any:
            t0 = clock()
            try:
                return fn(*args)
            finally:
                self.seconds[label] += clock() - t0
                self.calls[label] += 1
                self.total_calls += 1
        return timed


def fine_timer_slack() -> bool:
    """Asks Linux for 1 ns of timer slack on this thread (PR_SET_TIMERSLACK); True if granted.

    Why: the runner ends every settle with a spin_once that finds nothing to do, and the
    executor's zero-timeout wait then sleeps out the default 50 us of slack: 70 us per empty
    spin, 18 us with 1 ns (measured on the project's VM). Only timed waits of this thread
    change; elsewhere a no-op.
    """
    try:
        import ctypes
        return ctypes.CDLL(None, use_errno=True).prctl(29, 1, 0, 0, 0) == 0  # PR_SET_TIMERSLACK
    except (OSError, AttributeError):
        return False


def _parameters(values: dict[str, Any]) -> list:
    from rclpy.parameter import Parameter
    return [Parameter(k, value=v) for k, v in values.items()]


class LockstepMatch:
    """Builds the stack in one process. `step()` plays one frame; `close()` ends it."""

    def __init__(self, cfg: MatchConfig, context: Any = None) -> None:
        import rclpy
        from rclpy.context import Context

        from soccer_msgs_py.dds import use_project_profile
        if cfg.rival.kind == OpponentKind.RADIO:
            raise ValueError('the lockstep runner cannot wait for a team it does not run: '
                             'play --opponent radio with soccer-match')
        use_project_profile()
        self.cfg = cfg
        self._own_context = context is None
        self._claimed = context is None and cfg.domain is None   # released by close()
        if context is None:
            context = Context()
            self.domain = cfg.domain if cfg.domain is not None else free_domain()
            rclpy.init(args=['--ros-args', '--log-level', cfg.log_level], context=context,
                       domain_id=self.domain)
        else:
            self.domain = context.get_domain_id()
        self.context = context
        fine_timer_slack()   # the thread that will spin (see there)
        self.rf_port = free_tcp_port()
        self.rf_port_opponent = free_tcp_port() if cfg.rival.is_stack else None
        self.params = node_parameters(cfg, self.rf_port, self.rf_port_opponent)
        # Each team's stack: None runs in this process, else the checkout whose programs run.
        self.stacks = cfg.stacks()
        self.yellow_params = (stack_parameters(cfg, Team.YELLOW, self.rf_port_opponent)
                              if Team.YELLOW in self.stacks else {})
        sim = self.params[NodeName.SIM]
        sim['lockstep'] = True
        del sim['real_time_factor']
        for name, extra in cfg.extra_parameters.items():
            self.params.setdefault(NodeName(name), {}).update(extra)
        self.nodes: dict[NodeName, Any] = {}          # the simulator and the root (blue) stack
        self.yellow_nodes: dict[NodeName, Any] = {}   # the yellow stack, when it runs here
        self.yellow_observer: Any = None
        self.external: Any = None                     # a stack of another checkout's processes
        self.timer = CallbackTimer()
        self.step_seconds = 0.0
        self.frames_stepped = 0
        self.stuck = StuckMeter()   # the ball's stuck time, from the simulator's ball
        self.unanswered = 0
        self.compute: list[float] = []
        self.compute_yellow: list[float] = []
        self.unanswered_yellow = 0
        self.recorder = None
        # Bytes each team's receiver had from bridges now gone.
        self._rf_base = {Team.BLUE: 0, Team.YELLOW: 0}
        # Frames counted by nodes since removed (the planner's plans, the bridge's commands).
        self._gone = {NodeName.PLANNER: 0, NodeName.RF_BRIDGE: 0}
        try:
            self._build()
        except BaseException:
            self.close()
            raise

    # --- construction -------------------------------------------------------------------
    def _make(self, name: NodeName, team: Team = Team.BLUE) -> Any:
        ctor = _node_class(name)
        params = self.params[name] if team == Team.BLUE else self.yellow_params[name]
        args = stack_ros_args(team)    # the namespace and the shared topics (none for blue)
        node = ctor(context=self.context, parameter_overrides=_parameters(params),
                    **({'cli_args': ['--ros-args', *args]} if args else {}))
        self._team_nodes(team)[name] = node
        if name != NodeName.SIM:
            self._drive_clock(node)
        self.executor.add_node(node)
        # Always wrapped: the runner knows the stack is idle when a spin runs no callback.
        self.timer.wrap_node(child_label(team, SUMMARY_LABELS[name]), node)
        self._entities_changed()
        return node

    def _team_nodes(self, team: Team) -> dict[NodeName, Any]:
        return self.nodes if team == Team.BLUE else self.yellow_nodes

    def _stack_nodes(self) -> list[Any]:
        """Every node of the stacks in this process (the simulator not)."""
        return [n for name, n in self.nodes.items() if name != NodeName.SIM] + list(
            self.yellow_nodes.values())

    def _drive_clock(self, node: Any) -> None:
        """The runner sets this node's ROS clock (see the module's docstring): its /clock
        subscription (its TimeSource's) goes, and its clock starts at the current sim time."""
        clock = node.get_clock()
        if clock.clock_type != ClockType.ROS_TIME or not clock.ros_time_is_active:
            return  # not on sim time: nothing to drive
        for sub in list(node.subscriptions):
            if sub.topic_name == topics.CLOCK:
                node.destroy_subscription(sub)
        sim = self.nodes.get(NodeName.SIM)
        if sim is not None:
            clock.set_ros_time_override(Time(nanoseconds=sim.world.time_ns))

    def _entities_changed(self) -> None:
        """Caches what _settle and _set_time look at (rebuilt when a node comes or goes)."""
        driven = [node for node in self._stack_nodes()
                  if node.get_clock().clock_type == ClockType.ROS_TIME
                  and node.get_clock().ros_time_is_active]
        self._clocks = [node.get_clock() for node in driven]
        # Within a frame (the slices) only timers run, so only their nodes' clocks need the
        # slice times; the others get the frame's time before its messages reach them.
        self._timer_clocks = [node.get_clock() for node in driven if node.timers]
        self._timers = self._sim_time_timers()

    def _build(self) -> None:
        from .monitor import MatchMonitor
        self.executor = _executor(self.cfg.executor, self.context)
        self.observer = MatchMonitor(lockstep=True, context=self.context)
        self.executor.add_node(self.observer)
        self.timer.wrap_node('observer', self.observer)
        if Team.YELLOW in self.stacks:
            # The yellow stack's topics, the simulator's from the root.
            self.yellow_observer = MatchMonitor(
                lockstep=True, context=self.context,
                cli_args=['--ros-args', *observer_ros_args(Team.YELLOW)])
            self.executor.add_node(self.yellow_observer)
            self.timer.wrap_node('observer', self.yellow_observer)
        # The sim first: its RF receivers must listen before the bridges connect.
        self.sim = self._make(NodeName.SIM)
        for team, checkout in self.stacks.items():
            if checkout is not None:
                self._start_external(team, checkout)
        # This checkout's nodes once the other stack is playing: they never see its handshake.
        for team, checkout in self.stacks.items():
            if checkout is None:
                for name in STACK_NODES:
                    self._make(name, team)
        if self.cfg.record:
            from soccer_recording.record import Recorder
            self.recorder = Recorder(self.observer, self.cfg.record)
        # Let discovery settle (one context: immediate, but the bridges must connect).
        bridges = [n[NodeName.RF_BRIDGE] for n in (self.nodes, self.yellow_nodes)
                   if NodeName.RF_BRIDGE in n]
        end = time.monotonic() + 5.0
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.01)
            if all(b.connected for b in bridges):
                break

    def _start_external(self, team: Team, checkout: Any) -> None:
        """Another checkout's stack: its programs as processes, on /clock (the simulator
        publishes it while they listen)."""
        from .external import ExternalStack
        from .teams import Opponent
        params = stack_parameters(self.cfg, team, self.rf_port if team == Team.BLUE
                                  else self.rf_port_opponent)
        bin_dir = Opponent(OpponentKind.STACK, checkout=checkout).bin_dir
        self.external = ExternalStack(team, bin_dir, params, self.domain, self.cfg.log_dir)
        self.external.wait_ready(self.observer, self._spin_a_little)
        # On the graph is not yet matched: the image and /clock must reach its nodes (its
        # vision reads the image, its four processes run on /clock) and its strategy's status
        # the observer that waits for it; then the kick-off image until its strategy answers
        # it (its processes matched to one another, which the runner cannot see).
        self.external.wait_matched(self._external_readers, (1, len(STACK_NODES), 1),
                                   self._spin_a_little)
        obs = self._external_observer()
        start_ns = self.sim.world.time_ns
        self.external.handshake(lambda: obs.strategy_answered(start_ns), self.sim.publish_now,
                                self._spin_a_little)
        end = time.monotonic() + HANDSHAKE_DRAIN_S   # its answers to repeats still on the way
        while time.monotonic() < end:
            self._spin_a_little()
        for o in (self.observer, self.yellow_observer):
            if o is not None:
                o.reset()

    def _external_observer(self) -> Any:
        return self.observer if self.external.team == Team.BLUE else self.yellow_observer

    def _external_readers(self) -> tuple[int, int, int]:
        """Matched: the simulator's image and /clock readers, and the publishers of the
        other stack's strategy status seen by its observer."""
        status = [sub.get_publisher_count() for sub in self._external_observer().subscriptions
                  if sub.topic_name.endswith(topics.STRATEGY_STATUS)]
        return (*self.sim.readers(), min(status, default=0))

    def _spin_a_little(self) -> None:
        self.executor.spin_once(timeout_sec=0.05)

    # --- play ------------------------------------------------------------------------------
    @property
    def sim_time(self) -> float:
        return float(self.sim_world().time)

    def sim_world(self) -> Any:
        return self.sim.world

    def step(self, wait: bool = True) -> bool:
        """Simulates one frame and spins until the stack has answered it; False on timeout.

        wait=False: only until the frame's own messages are out (a stack missing a node
        would never answer).
        """
        n_truth = len(self.observer.truth_stamps)
        self._play_slices()
        t0 = time.perf_counter()
        self._sync_rf()
        self.sim.step_frame()
        t1 = time.perf_counter()
        self.step_seconds += t1 - t0
        self.frames_stepped += 1
        w = self.sim_world()
        self.stuck.add(w.time, *w.ball_position)
        # The image's stamp, from the ground truth published with it.
        obs = self.observer
        self._set_time(w.time_ns)
        answered = self._spin_until(lambda: len(obs.truth_stamps) > n_truth)
        if not wait:
            self._settle()
            return answered
        stamp_ns = obs.truth_stamps[-1] if answered else None
        if answered:
            answered = self._spin_until(lambda: obs.strategy_answered(stamp_ns))
        if answered:
            self.compute.append(time.perf_counter() - t1)
        else:
            self.unanswered += 1
        yobs = self.yellow_observer
        if yobs is not None and stamp_ns is not None:
            # The second stack answers the same image (both teams' cameras see one field).
            if self._spin_until(lambda: yobs.strategy_answered(stamp_ns)):
                self.compute_yellow.append(time.perf_counter() - t1)
            else:
                self.unanswered_yellow += 1
                answered = False
        # Everything else this frame caused (paths, commands into the bridge, its writes).
        self._settle()
        return answered

    def _play_slices(self) -> None:
        """The next frame up to its end, in slices that end where a sim-time timer of the
        stack is due (the RF bridge's tick: 12.5 ms with packets, 25 ms with thesis frames),
        the stack settled after each: every timer runs at its own time, as in the real nodes
        on a machine that keeps up, and the simulator's receiver takes the bridge's bytes at
        the times they were written. A timer due at the frame's end runs with the frame."""
        advance = self.sim.advance_to_ns
        end = self.sim_world().time_ns + int(round(FRAME_PERIOD_S * 1e9))
        while True:
            now = self.sim_world().time_ns
            t = self._next_timer_ns()
            if t is None or not now < t < end:
                return
            ts = time.perf_counter()
            self._sync_rf()
            advance(t)
            self.step_seconds += time.perf_counter() - ts
            self._set_time(t, self._timer_clocks)
            self._settle()

    def _next_timer_ns(self) -> int | None:
        """When the next sim-time timer of the stack is due (None: none is). Only timers run
        within a frame, so the times between are played in one go."""
        due = None
        for tm in self._timers:
            if tm.is_canceled():
                continue
            until = tm.time_until_next_call()
            if until is not None:
                t = tm.clock.now().nanoseconds + until
                due = t if due is None else min(due, t)
        return due

    def _sync_rf(self) -> None:
        """Before sim time moves on, the simulator's receiver has read every byte the bridge
        has handed to its socket, stamped with the current sim time as the advance would.

        Loopback TCP can hand them over some microseconds after the write (later on a loaded
        machine); read one step later, they would take effect later and change the match.
        """
        for team in self.stacks:
            self._sync_team_rf(team)

    def _sync_team_rf(self, team: Team) -> None:
        bridge = self._team_nodes(team).get(NodeName.RF_BRIDGE)
        rf = getattr(self.sim, 'rf' if team == Team.BLUE else 'rf_opponent', None)
        link = getattr(bridge, 'link', None)
        if link is None or rf is None:
            return
        want = self._rf_base[team] + link.bytes_written
        end = None
        while rf.bytes_total < want:
            rf.poll(self.sim_world().time)
            if rf.bytes_total >= want:
                return
            now = time.perf_counter()
            end = end or now + RF_SYNC_TIMEOUT_S
            if now > end:   # lost (a connection reset): count from here
                self._rf_base[team] = rf.bytes_total - link.bytes_written
                return

    def _set_time(self, t_ns: int, clocks: list | None = None) -> None:
        """Every sim-time node's clock (or those given) to t_ns (what /clock at t_ns does
        through TimeSource)."""
        t = Time(nanoseconds=t_ns)
        for c in self._clocks if clocks is None else clocks:
            c.set_ros_time_override(t)

    def _sim_time_timers(self) -> list:
        out = []
        for node in self._stack_nodes():
            for tm in node.timers:
                if tm.clock.clock_type == ClockType.ROS_TIME:
                    out.append(tm)
        return out

    def _settle(self) -> None:
        """Spins until no sim-time timer is due and a spin runs no callback: all that this
        moment of sim time causes has happened (the clocks are set before, by _set_time).

        In-process delivery is synchronous (a message is queued when published), so this
        makes the order of callbacks, and so a seeded run, repeat. The last, empty, spin is
        needed even when nothing seems due: it also takes the executor's own event for the
        clock jump (rclpy's EventsExecutor re-checks a clock's timers on it; two such events
        left queued would both dispatch the same due timer, a tick too many).
        """
        end = time.perf_counter() + self.cfg.frame_timeout
        timers = self._timers
        if self.recorder is not None:
            self.timer.wrap_node('observer', self.observer)  # the recorder's new subscriptions
        while time.perf_counter() < end:
            if any(tm.is_ready() for tm in timers if not tm.is_canceled()):
                self.executor.spin_once(timeout_sec=0.05)
                continue
            n = self.timer.total_calls
            self.executor.spin_once(timeout_sec=0.0)
            if self.timer.total_calls == n:
                return

    def _spin_until(self, cond: Callable[[], bool]) -> bool:
        end = time.perf_counter() + self.cfg.frame_timeout
        while not cond():
            if time.perf_counter() > end:
                return False
            self.executor.spin_once(timeout_sec=0.05)
        return True

    def spin_for(self, wall_s: float) -> None:
        end = time.perf_counter() + wall_s
        while time.perf_counter() < end:
            self.executor.spin_once(timeout_sec=0.01)

    def robots_stopped(self) -> bool:
        """True when no home robot's wheels are commanded (its frame ran out, or a stop)."""
        from soccer_msgs_py.rf_protocol import wheels
        w = self.sim_world()
        return all(not w.command_active(i) or wheels(*w.home[i].command) == (0, 0)
                   for i in range(len(w.home)))

    def remove_node(self, name: NodeName) -> None:
        """Takes a node out of the stack (as if its process died): destroyed, no goodbye."""
        name = NodeName(name)
        node = self.nodes.pop(name)
        self.executor.remove_node(node)
        link = getattr(node, 'link', None) if name == NodeName.RF_BRIDGE else None
        if link is not None:
            self._rf_base[Team.BLUE] += link.bytes_written   # still to be read from the socket
        if name in self._gone:
            self._gone[name] += self._node_count(name, node)
        node.destroy_node()
        self._entities_changed()

    def add_node(self, name: NodeName) -> Any:
        """(Re)starts a node of the stack, with the match's parameters."""
        return self._make(NodeName(name))

    def run(self, progress: Callable[[dict], None] | None = None,
            every_s: float = 1.0) -> dict:
        self.cpu0 = time.process_time()
        wall0 = time.perf_counter()
        last = wall0
        n_frames = int(math.ceil(self.cfg.duration / FRAME_PERIOD_S - 1e-9))
        for _ in range(n_frames):
            self.step()
            now = time.perf_counter()
            if progress is not None and now - last >= every_s:
                last = now
                progress(self.brief(now - wall0))
        return self.summary(time.perf_counter() - wall0)

    @staticmethod
    def _node_count(name: NodeName, node: Any) -> int:
        return int(getattr(node, 'plans' if name == NodeName.PLANNER else 'commands_in', 0))

    def frames_of(self, name: NodeName, team: Team = Team.BLUE) -> int | None:
        """Paths the planner published / commands the bridge received, restarts included
        (None for a stack of processes: the runner does not see their counters)."""
        if team == Team.YELLOW:
            node = self.yellow_nodes.get(name)
            return None if node is None else self._node_count(name, node)
        node = self.nodes.get(name)
        if node is None and self.stacks.get(Team.BLUE) is not None:
            return None
        return self._gone[name] + (self._node_count(name, node) if node is not None else 0)

    def brief(self, wall: float) -> dict:
        w = self.sim_world()
        return {'time': self.sim_time, 'duration': self.cfg.duration, 'score': list(w.score),
                'wall': wall, 'frames': self.frames_stepped}

    def summary(self, wall: float) -> MatchSummary:
        w = self.sim_world()
        cpu = time.process_time() - getattr(self, 'cpu0', 0.0)
        played = self.frames_stepped * FRAME_PERIOD_S
        colours = ColourScore.of_world(w.score, self.cfg.home_team)
        obs = self.observer
        frames = {'sim': self.frames_stepped, 'vision': obs.counts['vision'],
                  'planner': self.frames_of(NodeName.PLANNER), 'strategy': obs.counts['strategy'],
                  'rf_bridge': self.frames_of(NodeName.RF_BRIDGE)}
        busy = dict(self.timer.seconds)
        busy['sim_step'] = self.step_seconds
        accounted = sum(busy.values())
        profile = {k: round(v, 4) for k, v in busy.items()}
        profile['executor_and_other'] = round(max(0.0, wall - accounted), 4)
        per_frame_ms = {k: round(1000.0 * v / max(1, self.frames_stepped), 3)
                        for k, v in profile.items()}
        extra: dict[str, Any] = {
            # The referee's free balls (a ball stuck 10 s; docs/sim.md): how much of the match
            # was deadlock.
            'free_balls': [{'time': round(float(f['time']), 3),
                            'from': [round(v, 3) for v in f['from']],
                            'to': [round(v, 3) for v in f['to']]} for f in w.free_balls],
            # Issue 16's stuck ball (within 5 cm for 2 s or more), seconds of the match.
            'stuck_s': round(self.stuck.finish(), 3),
            'air_latency_note': 'command age on simulated time (lockstep)',
            # This process's CPU time (all its threads): less disturbed than wall time when
            # other programs share the machine.
            'cpu_time': round(cpu, 3),
            'real_time_factor_cpu': round(played / cpu, 3) if cpu > 0 else None,
        }
        if self.cfg.profile:
            extra.update(profile_seconds=profile, profile_ms_per_frame=per_frame_ms)
        extra.update(colours.summary_keys(), teams=summary_teams(self.cfg))
        yobs = self.yellow_observer
        if yobs is not None:
            extra['yellow'] = {
                'frames': {'vision': yobs.counts['vision'],
                           'planner': self.frames_of(NodeName.PLANNER, Team.YELLOW),
                           'strategy': yobs.counts['strategy'],
                           'rf_bridge': self.frames_of(NodeName.RF_BRIDGE, Team.YELLOW)},
                'dropped': {'unanswered': self.unanswered_yellow, **yobs.dropped()},
                'compute_latency': latency_figures(self.compute_yellow),
                'air_latency': yobs.air_latency()}
        if self.external is not None:
            extra['external_logs'] = str(self.external.log_dir)
        dropped = obs.dropped()
        return MatchSummary(
            cfg=self.cfg, mode='in-process', score=colours.home_score,
            goals=colours.goals(w.goals),
            duration=round(self.sim_time, 3), frames=frames,
            dropped={'unanswered': self.unanswered, **dropped},
            compute_latency=latency_figures(self.compute), air_latency=obs.air_latency(),
            wall_time=round(wall, 3),
            real_time_factor=round(self.sim_time / wall, 3) if wall > 0 else None,
            record=self.cfg.record,
            end='duration reached' if self.sim_time >= self.cfg.duration - 1e-9 else 'stopped',
            domain=self.domain, extra=extra)

    def close(self) -> None:
        import rclpy
        if self.recorder is not None:
            with contextlib.suppress(Exception):
                self.recorder.close()
            self.recorder = None
        ex = getattr(self, 'executor', None)
        # The simulator goes last: a bridge whose radio (the simulator's receiver) closed
        # before it would report a failed port and reopen it.
        yellow = getattr(self, 'yellow_nodes', {})
        nodes = [n for name, n in self.nodes.items() if name != NodeName.SIM]
        nodes += list(yellow.values())
        nodes += [n for name, n in self.nodes.items() if name == NodeName.SIM]
        for node in nodes:
            with contextlib.suppress(Exception):
                if ex is not None:
                    ex.remove_node(node)
                node.destroy_node()
        self.nodes.clear()
        yellow.clear()
        if getattr(self, 'external', None) is not None:
            self.external.close()
            self.external = None
        for obs in (getattr(self, 'observer', None), getattr(self, 'yellow_observer', None)):
            if obs is not None:
                with contextlib.suppress(Exception):
                    obs.destroy_node()
        if ex is not None:
            with contextlib.suppress(Exception):
                ex.shutdown()
        if self._own_context:
            rclpy.try_shutdown(context=self.context)
        if getattr(self, '_claimed', False):
            release_domain(self.domain)
            self._claimed = False

    def __enter__(self) -> LockstepMatch:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()


def _node_class(name: NodeName) -> Any:
    if name == NodeName.SIM:
        from soccer_sim.node import SimNode
        return SimNode
    if name == NodeName.VISION:
        from soccer_vision.node import VisionNode
        return VisionNode
    if name == NodeName.PLANNER:
        from soccer_planner.node import PlannerNode
        return PlannerNode
    if name == NodeName.STRATEGY:
        from soccer_strategy.node import StrategyNode
        return StrategyNode
    if name == NodeName.RF_BRIDGE:
        from soccer_rf_bridge.node import RfBridgeNode
        return RfBridgeNode
    raise KeyError(name)


def _executor(kind: ExecutorKind, context: Any) -> Any:
    if kind == ExecutorKind.EVENTS:
        from rclpy.experimental import EventsExecutor
        return EventsExecutor(context=context)
    from rclpy.executors import SingleThreadedExecutor
    return SingleThreadedExecutor(context=context)


def run_match(cfg: MatchConfig | None = None,
              progress: Callable[[dict], None] | None = None) -> MatchSummary:
    """Plays one lockstep match in this process and returns its summary."""
    with LockstepMatch(cfg or MatchConfig()) as m:
        return m.run(progress)


def main(argv: list[str] | None = None) -> None:
    """`python -m soccer_bringup.lockstep`: one lockstep match; its summary printed, and JSON."""
    import argparse
    import json
    import sys

    from soccer_sim.world import OPPONENT_POLICIES

    from .config import parse_resolution
    from .summary import format_summary
    p = argparse.ArgumentParser(prog='python -m soccer_bringup.lockstep',
                                description='One lockstep in-process match.')
    p.add_argument('--duration', type=float, default=60.0)
    p.add_argument('--seed', type=int, default=1)
    p.add_argument('--opponent', choices=OPPONENT_POLICIES, default='chasers')
    p.add_argument('--resolution', default='320x240')
    p.add_argument('--record', metavar='DIR')
    p.add_argument('--summary', metavar='FILE')
    p.add_argument('--executor', choices=[k.value for k in ExecutorKind],
                   default=ExecutorKind.EVENTS.value)
    a = p.parse_args(argv)
    w, h = parse_resolution(a.resolution)
    cfg = MatchConfig(duration=a.duration, seed=a.seed, opponent=a.opponent, width=w, height=h,
                      record=a.record, executor=ExecutorKind(a.executor), log_level='warn')

    def progress(b: dict) -> None:
        print(f"\rt {b['time']:6.1f}/{b['duration']:.0f} s  score {b['score'][0]}:{b['score'][1]}"
              f"  x{b['time'] / max(b['wall'], 1e-9):.2f}", end='', file=sys.stderr, flush=True)
    s = run_match(cfg, progress).to_dict()
    print(file=sys.stderr)
    if a.summary:
        with open(a.summary, 'w') as f:
            json.dump(s, f, indent=2)
    print(format_summary(s))
    print('profile    ms per frame: ' + ', '.join(f'{k} {v:.2f}' for k, v in
                                                 sorted(s.get('profile_ms_per_frame', {}).items(),
                                                        key=lambda kv: -kv[1])))


if __name__ == '__main__':
    main()
