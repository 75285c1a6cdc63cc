"""A light observer for the in-process runner: which frames the stack has answered.

Unlike the multi-process monitor it does not take the camera image (the runner knows when it
stepped); it reads the image stamp from /sim/ground_truth, published with every image. Paths
and commands it does not take either (five messages a frame): the runner counts them from
the planner's plans and the bridge's received commands.
"""
from __future__ import annotations

from typing import Any

from diagnostic_msgs.msg import DiagnosticArray
from rclpy.node import Node

from .monitor import cdr_header_stamp_ns, parse_diagnostics, subscribe_outputs
from .stats import dropped


class StackObserver(Node):
    def __init__(self, robot_ids=(0, 1, 2), **kwargs: Any) -> None:
        super().__init__('soccer_runner_observer', **kwargs)
        self.counts = {'vision': 0, 'strategy': 0, 'rf_status': 0}
        self.truth_stamps: list[int] = []
        self.vision_stamps: list[int] = []
        self.strategy_stamps: list[int] = []
        self._strategy_set: set[int] = set()
        self.rf_status: dict[str, dict[str, str]] = {}
        self.rf_history: list[dict[str, dict[str, str]]] = []
        subscribe_outputs(self)

    def _on_truth(self, data: bytes) -> None:
        self.truth_stamps.append(cdr_header_stamp_ns(data))

    def _on_vision(self, data: bytes) -> None:
        self.counts['vision'] += 1
        self.vision_stamps.append(cdr_header_stamp_ns(data))

    def _on_strategy(self, data: bytes) -> None:
        self.counts['strategy'] += 1
        s = cdr_header_stamp_ns(data)
        self.strategy_stamps.append(s)
        self._strategy_set.add(s)

    def _on_rf(self, msg: DiagnosticArray) -> None:
        self.counts['rf_status'] += 1
        self.rf_status = parse_diagnostics(msg)
        self.rf_history.append(self.rf_status)

    def last_image_stamp_ns(self) -> int | None:
        return self.truth_stamps[-1] if self.truth_stamps else None

    def strategy_answered(self, stamp_ns: int) -> bool:
        return stamp_ns in self._strategy_set

    def dropped(self) -> dict[str, int]:
        return {'vision': dropped(self.truth_stamps, self.vision_stamps),
                'strategy': dropped(self.vision_stamps, self.strategy_stamps)}

    def air_latency(self, compute: dict | None = None) -> dict:
        from .match import air_latency
        return air_latency(self.rf_history, compute)
