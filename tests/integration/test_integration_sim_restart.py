"""A restarted simulator under a running stack (issue 17): the strategy answers the new
simulator's images at once, not once its clock reaches where the old one stopped."""
from __future__ import annotations

import signal
import time

import pytest
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rosutil import start_node, stop_node

from soccer_msgs_py import convert, topics
from soccer_msgs_py.qos import RELIABLE

pytestmark = pytest.mark.timeout(300)
SIM_TIME = ('-p', 'use_sim_time:=true')


def test_the_strategy_answers_a_restarted_simulator_at_once(ros_domain, ros_context):
    node = Node('restart_watch', context=ros_context)
    ex = SingleThreadedExecutor(context=ros_context)
    ex.add_node(node)
    got: list[tuple[float, float, str]] = []   # (wall time, stamp, state)

    def on_status(m: DiagnosticArray) -> None:
        state = next((s.message for s in m.status if s.name == 'strategy'), '')
        got.append((time.monotonic(), convert.stamp_to_sec(m.header.stamp), state))

    node.create_subscription(DiagnosticArray, topics.STRATEGY_STATUS, on_status, RELIABLE)

    def spin_until(cond, timeout: float) -> bool:
        end = time.monotonic() + timeout
        while time.monotonic() < end and not cond():
            ex.spin_once(timeout_sec=0.05)
        return cond()

    sim_args = ('-p', 'rf_port:=0', '-p', 'noise:=0.0')
    procs = [start_node('soccer-vision', ros_domain, *SIM_TIME),
             start_node('soccer-strategy', ros_domain, *SIM_TIME)]
    sim = start_node('soccer-sim', ros_domain, *sim_args)
    try:
        # A first run long enough that the new simulator's answers before its old end leave
        # room for discovery on a loaded machine (the new simulator is a new participant).
        assert spin_until(lambda: got and got[-1][1] > 12.0, 120.0), 'no status past 12 s'
        old_end = got[-1][1]
        rc, _out, err = stop_node(sim, signal.SIGINT)
        assert rc == 0, err
        got.clear()
        restarted = time.monotonic()
        sim = start_node('soccer-sim', ros_domain, *sim_args)
        # the new simulator's images, answered and acted on (not stale) within a few seconds
        # of wall time: its clock reaches the old end only after old_end seconds of play
        assert spin_until(lambda: any(s < old_end - 2.0 and st != 'stale' for _, s, st in got),
                          60.0), got[-5:]
        first = min(w for w, s, st in got if s < old_end - 2.0 and st != 'stale')
        new_stamps = [s for _, s, _ in got if s < old_end - 2.0]
        # answered from the new simulator's first seconds on, not from where the old one was
        assert min(new_stamps) < old_end / 2.0, (old_end, new_stamps[:5])
        assert first - restarted < 30.0
    finally:
        stop_node(sim, signal.SIGINT)
        errs = [stop_node(p, signal.SIGINT)[2] for p in procs]
        ex.shutdown()
        node.destroy_node()
    assert all('Traceback' not in e for e in errs), errs
    assert 'jumped back' in errs[1]
