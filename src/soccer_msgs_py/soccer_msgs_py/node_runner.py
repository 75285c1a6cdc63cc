"""Runs one node as a console script: clean exit on SIGINT/SIGTERM, one-line start errors.

Every `soccer-*` node's main() is `run_node(MyNode)`. The Fast DDS profile is applied first.
run_node also guards every callback (guard_callbacks): no message of any content stops a node.
`--help` before any `--ros-args` prints the node's parameters and exits without starting it.
"""
from __future__ import annotations

import contextlib
import functools
import os
import re
import signal
import sys
import threading
import time
import traceback
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from .dds import use_project_profile

GUARD_LOG_PERIOD_S = 5.0   # one line per callback and this many seconds, however many fail


class StartupError(Exception):
    """A node cannot start (bad parameter, missing port): the message is the one line shown."""


class RefusedInput(ValueError):
    """A message a callback refuses (wrong frame, stamp from the future): the guard logs the
    message, throttled, without a traceback, and the node goes on."""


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


# --- callbacks -------------------------------------------------------------------------------
class _Throttle:
    """Per key: the first failure is logged at once, then one line per period with a count."""

    def __init__(self, period: float = GUARD_LOG_PERIOD_S) -> None:
        self.period = period
        self._next: dict[str, float] = {}
        self._skipped: dict[str, int] = {}

    def due(self, key: str) -> int | None:
        """None while throttled; else how many failures were not logged since the last line."""
        now = time.monotonic()
        if now < self._next.get(key, -1.0):
            self._skipped[key] = self._skipped.get(key, 0) + 1
            return None
        self._next[key] = now + self.period
        return self._skipped.pop(key, 0)


def _where(e: BaseException) -> str:
    tb = traceback.extract_tb(e.__traceback__)
    if not tb:
        return ''
    f = tb[-1]
    return f' (at {Path(f.filename).name}:{f.lineno} in {f.name})'


def _guarded(node: Any, what: str, fn: Callable[..., Any]) -> Callable[..., Any]:
    @functools.wraps(fn)   # keeps fn's signature: rclpy reads it to pass MessageInfo/TimerInfo
    def call(*args: Any) -> Any:
        try:
            return fn(*args)
        except RefusedInput as e:
            _report(node, what, f'refused: {e}', 'warning')
        except Exception as e:   # noqa: BLE001 (the node goes on; the line says why)
            _report(node, what, f'failed: {type(e).__name__}: {e}{_where(e)}', 'error')
        return None
    return call


def _report(node: Any, what: str, text: str, level: str) -> None:
    throttle = node.__dict__.setdefault('_soccer_guard_throttle', _Throttle())
    # One line per callback and kind of failure: the same text but for its numbers.
    skipped = throttle.due(what + ': ' + _NUMBER.sub('#', text))
    if skipped is None:
        return
    more = f' ({skipped} more since the last line)' if skipped else ''
    line = f'{what}: {text}'.splitlines()[0] + more
    logger = node.get_logger()
    (logger.warning if level == 'warning' else logger.error)(line)


_NUMBER = re.compile(r'[-+]?\d[\d.e+-]*')
_GUARD_INSTALLED = False


def guard_callbacks() -> None:
    """Makes every subscription and timer callback of every rclpy node in this process
    guarded: an exception logs one line per callback and GUARD_LOG_PERIOD_S, and the node
    goes on. Installed on rclpy's Node once, so the nodes need nothing of their own."""
    global _GUARD_INSTALLED
    if _GUARD_INSTALLED:
        return
    from rclpy.node import Node
    create_subscription, create_timer = Node.create_subscription, Node.create_timer

    @functools.wraps(create_subscription)
    def guarded_subscription(self, msg_type, topic, callback, *args, **kwargs):
        return create_subscription(self, msg_type, topic,
                                   _guarded(self, f'callback on {topic}', callback),
                                   *args, **kwargs)

    @functools.wraps(create_timer)
    def guarded_timer(self, period, callback, *args, **kwargs):
        name = getattr(callback, '__name__', 'timer')
        return create_timer(self, period, _guarded(self, f'timer {name}', callback),
                            *args, **kwargs)

    Node.create_subscription = guarded_subscription
    Node.create_timer = guarded_timer
    _GUARD_INSTALLED = True


# --- --help ------------------------------------------------------------------------------------
class _HelpDone(Exception):
    pass


def _node_name(make_node: Callable[..., Any]) -> str | None:
    """The node's name, from its constructor stopped at Node.__init__ (nothing else runs)."""
    from rclpy.node import Node
    names: list[str] = []
    init = Node.__init__

    def stop(self, node_name, *_a: Any, **_k: Any) -> None:
        names.append(str(node_name))
        raise _HelpDone

    Node.__init__ = stop
    try:
        with contextlib.suppress(_HelpDone):
            make_node()
    finally:
        Node.__init__ = init
    return names[0] if names else None


def _config_file(make_node: Callable[..., Any], name: str) -> Path | None:
    """share/<package>/config/<name>.yaml, installed or in the source tree (editable)."""
    module = sys.modules.get(getattr(make_node, '__module__', ''))
    package = (module.__name__.split('.')[0] if module else '')
    places = [Path(sys.prefix) / 'share' / package / 'config' / f'{name}.yaml']
    if module is not None and getattr(module, '__file__', None):
        places.append(Path(module.__file__).resolve().parents[1] / 'config' / f'{name}.yaml')
    return next((p for p in places if package and p.is_file()), None)


def _parameters_from_config(path: Path) -> list[tuple[str, str, str]]:
    """(name, default, comment) of each `name: value  # comment` under ros__parameters."""
    out: list[tuple[str, str, str]] = []
    inside = False
    for line in path.read_text().splitlines():
        if line.strip() == 'ros__parameters:':
            inside = True
            continue
        body, _, comment = line.partition(' #')
        if inside and ':' in body and body.startswith('    ') and body.strip():
            name, _, value = body.strip().partition(':')
            out.append((name.strip(), value.strip(), comment.strip()))
    return out


def _parameters_declared(make_node: Callable[..., Any]) -> list[tuple[str, str, str]]:
    """(name, default, description) as the constructor declares them, the constructor run
    only until its first publisher, subscription or timer (parameters come first)."""
    from rclpy.node import Node
    found: list[tuple[str, str, str]] = []
    saved = {m: getattr(Node, m) for m in ('declare_parameter', 'create_publisher',
                                           'create_subscription', 'create_timer',
                                           'create_service', 'create_client')}

    def declare_parameter(self, name, value=None, descriptor=None, ignore_override=False):
        if built:   # not those rclpy declares on every node
            found.append((name, repr(value), getattr(descriptor, 'description', '') or ''))
        return saved['declare_parameter'](self, name, value, descriptor, ignore_override=True)

    def stopper(m: str) -> Callable[..., Any]:
        def stop(self, *a: Any, **k: Any) -> Any:
            if not built:   # rclpy's own parameter services, made in Node.__init__
                return saved[m](self, *a, **k)
            raise _HelpDone
        return stop

    def init(self, *a: Any, **k: Any) -> None:
        saved['__init__'](self, *a, **k)
        built.append(True)

    built: list[bool] = []
    saved['__init__'] = Node.__init__
    try:
        Node.declare_parameter = declare_parameter
        Node.__init__ = init
        for m in saved:
            if m.startswith('create_'):
                setattr(Node, m, stopper(m))
        with contextlib.suppress(_HelpDone, StartupError):
            make_node().destroy_node()
    finally:
        for m, f in saved.items():
            setattr(Node, m, f)
    return found


def print_help(prog: str, make_node: Callable[..., Any]) -> None:
    """The node's parameters with defaults and descriptions, without starting the node: from
    its config/<node>.yaml when it has one (the simulator opens its port while it is built),
    else from its declarations."""
    module = sys.modules.get(getattr(make_node, '__module__', ''))
    doc = (module.__doc__ or '').strip() if module else ''
    print(f'usage: {prog} [--help] [--ros-args -p NAME:=VALUE ... --params-file FILE]')
    if doc:
        print('\n' + doc.splitlines()[0])
    name = _node_name(make_node)
    config = _config_file(make_node, name) if name else None
    params = _parameters_from_config(config) if config else _parameters_declared(make_node)
    print(f'\nparameters of {name or prog} (name, default, meaning):')
    width = max((len(n) for n, _, _ in params), default=0)
    vwidth = min(max((len(v) for _, v, _ in params), default=0), 24)
    for pname, value, text in params:
        print(f'  {pname:<{width}}  {value:<{vwidth}}  {text}')
    if config:
        print(f'\n(from {config})')


# --- running ------------------------------------------------------------------------------------
def run_node(make_node: Callable[..., Any], argv: Sequence[str] | None = None,
             prog: str | None = None) -> int:
    use_project_profile()
    import rclpy
    from rclpy.exceptions import ParameterException
    from rclpy.executors import ExternalShutdownException
    from rclpy.signals import SignalHandlerOptions

    prog = prog or os.path.basename(sys.argv[0])
    argv = list(sys.argv if argv is None else argv)
    own = argv[1:argv.index('--ros-args')] if '--ros-args' in argv else argv[1:]
    help_wanted = '--help' in own or '-h' in own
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
    if help_wanted:
        try:
            print_help(prog, make_node)
        finally:
            rclpy.try_shutdown()
        return 0
    guard_callbacks()
    node = None
    try:
        try:
            node = make_node()
        # Only the node's own start-up errors (and a parameter of the wrong type) are one
        # line: anything else is a programming error and keeps its traceback.
        except (StartupError, ParameterException) as e:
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
