"""Runs one node as a console script: clean exit on SIGINT/SIGTERM, one-line start errors.

Every `soccer-*` node's main() is `run_node(MyNode)`. The Fast DDS profile is applied first.
"""
from __future__ import annotations

import contextlib
import os
import signal
import sys
import threading
from collections.abc import Callable, Sequence
from typing import Any

from .dds import use_project_profile


class StartupError(Exception):
    """A node cannot start (bad parameter, missing port): the message is the one line shown."""


def declare(node: Any, name: str, default: Any, description: str = '') -> Any:
    """Declares a parameter with a default and returns its value."""
    from rcl_interfaces.msg import ParameterDescriptor
    return node.declare_parameter(name, default, ParameterDescriptor(description=description)).value


def make_executor(context=None):
    """The executor every node spins on.

    rclpy's EventsExecutor by default: the SingleThreadedExecutor rebuilds its wait set on
    every spin, which in a full match cost twice the CPU and 3.8x the p95 latency (measured,
    docs/match.md). SOCCER_EXECUTOR=single selects the classic one.
    """
    if os.environ.get('SOCCER_EXECUTOR', 'events') == 'single':
        from rclpy.executors import SingleThreadedExecutor
        return SingleThreadedExecutor(context=context)
    from rclpy.experimental import EventsExecutor
    return EventsExecutor(context=context)


def run_node(make_node: Callable[..., Any], argv: Sequence[str] | None = None,
             prog: str | None = None) -> int:
    use_project_profile()
    import rclpy
    from rclpy.exceptions import ParameterException
    from rclpy.executors import ExternalShutdownException
    from rclpy.signals import SignalHandlerOptions

    prog = prog or os.path.basename(sys.argv[0])
    argv = list(sys.argv if argv is None else argv)
    stop = threading.Event()

    def on_signal(signum: int, _frame: Any) -> None:
        stop.set()

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    try:
        rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
    except Exception as e:  # bad --ros-args
        print(f'{prog}: cannot start: {e}'.splitlines()[0], file=sys.stderr)
        return 2
    node = None
    try:
        try:
            node = make_node()
        except (StartupError, ParameterException, ValueError, TypeError, OSError) as e:
            print(f'{prog}: cannot start: {e}'.splitlines()[0], file=sys.stderr)
            return 2
        executor = make_executor()
        executor.add_node(node)
        while not stop.is_set() and rclpy.ok():
            executor.spin_once(timeout_sec=0.1)
        return 0
    except (KeyboardInterrupt, ExternalShutdownException):
        return 0
    finally:
        if node is not None:
            # Ending anyway: a node half torn down by a signal may fail to destroy.
            with contextlib.suppress(Exception):
                node.destroy_node()
        rclpy.try_shutdown()
