"""The match's observer node, for both runners: frames per node, dropped frames, latencies.

It listens the way any user's tool would, through the topics of INTERFACES.md: ground truth,
vision and the strategy's status (its header stamp is the stamp of the image it was made
from), all taken serialized (only their stamps are read), and the RF bridge's status (the
bridge's own measure of command age to the first byte on the wire). For the multi-process
match (`lockstep=False`) also /clock, the score, the camera image, paths and commands. The
lockstep runner knows when it stepped and counts paths and commands in the nodes, so it
leaves those out (six messages a frame).
"""
from __future__ import annotations

import time
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseArray
from nav_msgs.msg import Path
from rclpy.node import Node
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Image
from std_msgs.msg import UInt8MultiArray

from soccer_msgs_py import topics
from soccer_msgs_py.qos import SENSOR_SUB
from soccer_msgs_py.topics import ROBOT_IDS, NodeName
from soccer_msgs_py.wire import cdr

from .stats import GoalLog, StampMatcher, dropped
from .summary import air_latency

# Best effort matches every publisher (reliable or not); deep enough for bursts.
ANY_SUB = QoSProfile(depth=50, history=HistoryPolicy.KEEP_LAST,
                     reliability=ReliabilityPolicy.BEST_EFFORT)


def parse_diagnostics(msg: DiagnosticArray) -> dict[str, dict[str, str]]:
    """{status name: {key: value}} of one DiagnosticArray."""
    return {s.name: {kv.key: kv.value for kv in s.values} for s in msg.status}


class MatchMonitor(Node):
    def __init__(self, lockstep: bool = False, keep_stamps: int = 100_000,
                 **kwargs: Any) -> None:
        super().__init__(NodeName.MATCH_MONITOR.value, **kwargs)
        self.wall = time.monotonic
        self._keep = keep_stamps
        self.reset()
        # Raw where a stamp or a count is all the monitor needs (no deserialising: the
        # monitor shares the machine with the nodes it measures).
        self.create_subscription(PoseArray, topics.SIM_GROUND_TRUTH, self._on_truth, ANY_SUB,
                                 raw=True)
        self.create_subscription(PoseArray, topics.VISION_HOME, self._on_vision, ANY_SUB,
                                 raw=True)
        self.create_subscription(DiagnosticArray, topics.STRATEGY_STATUS, self._on_strategy,
                                 ANY_SUB, raw=True)
        self.create_subscription(DiagnosticArray, topics.RF_STATUS, self._on_rf, ANY_SUB)
        if lockstep:
            return
        self.create_subscription(Clock, topics.CLOCK, self._on_clock, ANY_SUB, raw=True)
        self.create_subscription(UInt8MultiArray, topics.GAME_SCORE, self._on_score, ANY_SUB,
                                 raw=True)
        self.create_subscription(Image, topics.CAMERA_IMAGE, self._on_image, SENSOR_SUB, raw=True)
        for n in ROBOT_IDS:
            self.create_subscription(Path, topics.robot_path(n), self._on_path, ANY_SUB,
                                     raw=True)
            self.create_subscription(UInt8MultiArray, topics.robot_command(n), self._on_command,
                                     ANY_SUB, raw=True)

    def reset(self) -> None:
        """Forgets everything seen (a runner's start-up handshake is not part of the match)."""
        self.sim_time = 0.0
        self.goals = GoalLog()
        self.image_stamps: list[int] = []
        self.truth_stamps: list[int] = []
        self.vision_stamps: list[int] = []
        self.strategy_stamps: list[int] = []
        self._strategy_set: set[int] = set()
        self.counts = {'sim': 0, 'vision': 0, 'planner': 0, 'strategy': 0, 'commands': 0,
                       'rf_status': 0}
        self.vision_lat = StampMatcher()
        self.compute_lat = StampMatcher()
        self.rf_status: dict[str, dict[str, str]] = {}
        self.rf_history: list[dict[str, dict[str, str]]] = []

    # --- callbacks -----------------------------------------------------------------------
    def _on_clock(self, data: bytes) -> None:
        sec, nsec = cdr.decode_clock(data)   # 100 a second: taken serialized
        self.sim_time = sec + nsec * 1e-9

    def _on_score(self, raw: bytes) -> None:
        data = cdr.decode_uint8_multi_array(raw)[2]
        if len(data) >= 2:
            self.goals.update(data[0], data[1], self.sim_time)

    def _on_image(self, data: bytes) -> None:
        stamp = cdr.header_stamp_ns(data)
        self._append(self.image_stamps, stamp)
        self.counts['sim'] += 1
        now = self.wall()
        self.vision_lat.source(stamp, now)
        self.compute_lat.source(stamp, now)

    def _on_truth(self, data: bytes) -> None:
        self._append(self.truth_stamps, cdr.header_stamp_ns(data))

    def _on_vision(self, data: bytes) -> None:
        stamp = cdr.header_stamp_ns(data)
        self._append(self.vision_stamps, stamp)
        self.counts['vision'] += 1
        self.vision_lat.answer(stamp, self.wall())

    def _on_strategy(self, data: bytes) -> None:
        stamp = cdr.header_stamp_ns(data)
        self._append(self.strategy_stamps, stamp)
        self._strategy_set.add(stamp)
        self.counts['strategy'] += 1
        self.compute_lat.answer(stamp, self.wall())

    def _on_rf(self, msg: DiagnosticArray) -> None:
        self.counts['rf_status'] += 1
        self.rf_status = parse_diagnostics(msg)
        self.rf_history.append(self.rf_status)
        del self.rf_history[:-400]

    def _on_path(self, _data: bytes) -> None:
        self.counts['planner'] += 1

    def _on_command(self, _data: bytes) -> None:
        self.counts['commands'] += 1

    def _append(self, lst: list[int], stamp: int) -> None:
        lst.append(stamp)
        if len(lst) > self._keep:
            del lst[: len(lst) - self._keep]

    # --- figures ----------------------------------------------------------------------
    def strategy_answered(self, stamp_ns: int) -> bool:
        return stamp_ns in self._strategy_set

    def frames(self) -> dict[str, int]:
        return {'sim': self.counts['sim'], 'vision': self.counts['vision'],
                'planner': self.counts['planner'], 'strategy': self.counts['strategy'],
                'rf_bridge': self.counts['commands']}

    def dropped(self) -> dict[str, int]:
        produced = set(self.image_stamps) | set(self.truth_stamps)
        return {'vision': dropped(produced, self.vision_stamps),
                'strategy': dropped(self.vision_stamps, self.strategy_stamps)}

    def air_latency(self, compute: dict | None = None) -> dict:
        return air_latency(self.rf_history, compute)
