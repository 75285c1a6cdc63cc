"""`soccer-strategy`: the strategy node (thesis chapter 5) around soccer_strategy.strategy.

In: /vision/home_robots, /vision/opponents, /vision/ball (assembled by stamp), /robot_N/path,
/soccer/stop. Out, on every snapshot: /robot_N/goal, /robot_N/command, /strategy/status.
The vision topics and paths are taken, and the outputs published, serialized
(soccer_msgs_py.wire.cdr: the same bytes rclpy would make, without message objects).
"""
from __future__ import annotations

import sys

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PointStamped, PoseArray
from nav_msgs.msg import Path
from rclpy.node import Node
from std_msgs.msg import Bool, UInt8MultiArray

from soccer_msgs_py import convert, topics
from soccer_msgs_py.assembly import MAX_FUTURE_S, Piece, WorldAssembler
from soccer_msgs_py.node_runner import StartupError, declare, run_node
from soccer_msgs_py.qos import LATCHED, RELIABLE, SENSOR_SUB
from soccer_msgs_py.types import STOP_COMMAND, WorldSnapshot
from soccer_msgs_py.wire import cdr

from . import constants as C
from .strategy import State, Status, Strategy


class StrategyNode(Node):
    def __init__(self, **kwargs) -> None:
        super().__init__(topics.NodeName.STRATEGY.value, **kwargs)
        self.keeper_id = int(declare(self, 'keeper_id', 0,
                                     'home robot that keeps goal (NK, thesis 5.3)'))
        self.max_age = float(declare(self, 'max_age', C.MAX_AGE,
                                     'seconds: older snapshots and paths are not acted on'))
        # Pose extrapolation (WorldTracker), not the RF bridge's send-early `lead`.
        self.lead = float(declare(self, 'lead', C.CONTROL_LEAD,
                                  "seconds our robots' poses are extrapolated ahead "
                                  '(image-to-air latency)'))
        if not 0.0 <= self.lead <= 0.5:
            raise StartupError(f'lead must be 0..0.5 s, got {self.lead}')
        if self.keeper_id not in topics.ROBOT_IDS:
            raise StartupError(f'keeper_id must be one of {list(topics.ROBOT_IDS)}, '
                               f'got {self.keeper_id}')
        if not self.max_age > 0:
            raise StartupError(f'max_age must be positive, got {self.max_age}')
        max_future = float(declare(self, 'max_future', MAX_FUTURE_S,
                                   'seconds: snapshots stamped further ahead of the clock are '
                                   'refused'))
        if not max_future > 0:
            raise StartupError(f'max_future must be positive, got {max_future}')
        self.strategy = self._new_strategy()
        self.assembler = WorldAssembler(max_future_s=max_future)
        self.paths: dict[int, tuple[float, list[tuple[float, float]]]] = {}
        ids = topics.ROBOT_IDS
        self.goal_pubs = [self.create_publisher(PointStamped, topics.robot_goal(i), RELIABLE)
                          for i in ids]
        self.cmd_pubs = [self.create_publisher(UInt8MultiArray, topics.robot_command(i), RELIABLE)
                         for i in ids]
        self.status_pub = self.create_publisher(DiagnosticArray, topics.STRATEGY_STATUS, RELIABLE)
        self.create_subscription(PoseArray, topics.VISION_HOME, self._on_home, SENSOR_SUB,
                                 raw=True)
        self.create_subscription(PoseArray, topics.VISION_OPPONENTS, self._on_opponents,
                                 SENSOR_SUB, raw=True)
        self.create_subscription(PointStamped, topics.VISION_BALL, self._on_ball, SENSOR_SUB,
                                 raw=True)
        for i in ids:
            self.create_subscription(Path, topics.robot_path(i), lambda d, i=i: self._on_path(i, d),
                                     RELIABLE, raw=True)
        self.create_subscription(Bool, topics.STOP, self._on_stop, LATCHED)

    def _new_strategy(self) -> Strategy:
        return Strategy(keeper_id=self.keeper_id, max_age=self.max_age, lead=self.lead)

    # --- inputs ----------------------------------------------------------------------------
    def _now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _on_home(self, data: bytes) -> None:
        self._add(Piece.HOME, *convert.cdr_to_home(data))

    def _on_opponents(self, data: bytes) -> None:
        self._add(Piece.OPPONENTS, *convert.cdr_to_opponents(data))

    def _on_ball(self, data: bytes) -> None:
        self._add(Piece.BALL, *convert.cdr_to_ball(data))

    def _on_path(self, i: int, data: bytes) -> None:
        self.paths[i] = (self._now(), convert.cdr_to_path(data)[1])

    def _on_stop(self, msg: Bool) -> None:
        self.strategy.on_stop(bool(msg.data))
        if msg.data:  # stop at once, not at the next image
            for pub in self.cmd_pubs:
                pub.publish(convert.command_to_cdr(STOP_COMMAND))

    def _add(self, kind: Piece, stamp_ns: int, value: object) -> None:
        resets = self.assembler.resets
        world = self.assembler.add(kind, stamp_ns, value, self.get_clock().now().nanoseconds)
        if self.assembler.resets != resets:
            # Time restarted (a new simulator, a replay): trackers and role timers start afresh.
            self.get_logger().warning('vision time jumped back: strategy starts afresh')
            stopped = self.strategy.stopped
            self.strategy = self._new_strategy()
            self.strategy.on_stop(stopped)
            self.paths.clear()
        if world is not None:
            self._on_world(world)

    # --- one snapshot ----------------------------------------------------------------------
    def _on_world(self, world: WorldSnapshot) -> None:
        now = self._now()
        paths = {i: p for i, (t, p) in self.paths.items() if now - t <= self.max_age}
        out = self.strategy.update(world, paths, now)
        ns = convert.sec_to_ns(world.stamp)
        for i, pub in enumerate(self.goal_pubs):
            pub.publish(convert.point_to_cdr(out.goals.get(i), ns))
        for i, cmd in out.commands.items():
            if 0 <= i < len(self.cmd_pubs):
                self.cmd_pubs[i].publish(convert.command_to_cdr(cmd))
        self.status_pub.publish(status_to_cdr(out.status, ns))


_OK, _WARN = DiagnosticStatus.OK[0], DiagnosticStatus.WARN[0]   # level is a byte


def status_to_cdr(status: Status, stamp_ns: int) -> bytes:
    """/strategy/status, serialized: one entry for the team (state, ball region, score), one
    per robot; header frame_id empty."""
    region = '' if status.ball_region is None else str(status.ball_region)
    out = [cdr.StatusFields(level=_OK if status.state == State.PLAY else _WARN, name='strategy',
                            message=status.state, hardware_id='strategy',
                            values=[('state', status.state), ('ball_region', region),
                                    ('score', f'{status.score[0]}:{status.score[1]}')])]
    for i, rs in sorted(status.robots.items()):
        out.append(cdr.StatusFields(
            level=_OK if rs.active else _WARN, name=f'strategy/robot_{i}',
            message=f'{rs.label} {rs.role} {rs.behaviour}'.strip() if rs.active else 'not seen',
            hardware_id=f'robot_{i}',
            values=[('label', rs.label), ('role', rs.role), ('behaviour', rs.behaviour),
                    ('region', '' if rs.region is None else str(rs.region)),
                    ('ball_region', region), ('stalls', str(rs.stalls))]))
    return cdr.encode_diagnostic_array(cdr.ns_to_stamp(stamp_ns), '', out)


def main() -> None:
    sys.exit(run_node(StrategyNode))
