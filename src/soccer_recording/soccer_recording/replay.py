"""soccer-replay: publishes a recording's topics with their original timing.

    soccer-replay DIR [--rate R] [--loop] [--topics T ...] [--exclude T ...]
                      [--start S] [--duration S] [--clock-hz HZ] [--delay S]
                      [--wait-for-subscribers]

Topics may be glob patterns (`'/camera/*'`). Messages go out as the recorded CDR bytes, with
the recorded (offered) QoS, at their recorded reception times scaled by 1/rate. `/clock`: a
recording that holds /clock (the simulator's) replays it with the chosen topics (unless it
is excluded or --clock-hz is 0); otherwise /clock is generated from the recording's time at
--clock-hz, so nodes with use_sim_time follow it.

`Replayer(node, path, ...)` does the work for any node (`play()` blocks; `stop()` from another
thread); this module's main() runs it as a console script.
"""
from __future__ import annotations

import argparse
import fnmatch
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

from rclpy.node import Node

from soccer_msgs_py.node_runner import StartupError, run_node
from soccer_msgs_py.topics import CLOCK, NodeName

from .bagfile import BagReader, RecordingError

# Never replayed unless asked for by name: other nodes' logs and parameter changes.
DEFAULT_EXCLUDE = ('/rosout', '/parameter_events')


def select_topics(available: Sequence[str], topics: Sequence[str] | None,
                  exclude: Sequence[str] = ()) -> list[str]:
    """The recorded topics to play: `topics` (names or glob patterns, None = all but the
    default exclusions) minus `exclude`. A pattern that matches nothing is an error."""
    available = sorted(available)
    if topics:
        chosen: list[str] = []
        for pat in topics:
            hits = [t for t in available if fnmatch.fnmatchcase(t, pat)]
            if not hits:
                raise RecordingError(f'the recording has no topic {pat} (it has '
                                     f'{", ".join(available) or "none"})')
            chosen += [t for t in hits if t not in chosen]
    else:
        chosen = [t for t in available if t not in DEFAULT_EXCLUDE]
    chosen = [t for t in chosen if not any(fnmatch.fnmatchcase(t, p) for p in exclude)]
    if not chosen:
        raise RecordingError('no topic left to replay')
    return chosen


@dataclass
class ReplayStats:
    published: int = 0
    loops: int = 0


class Replayer:
    """Plays a recording into the graph through `node`'s publishers."""

    def __init__(self, node, path: str | Path, rate: float = 1.0,
                 topics: Sequence[str] | None = None, exclude: Sequence[str] = (),
                 start: float = 0.0, duration: float | None = None, loop: bool = False,
                 clock_hz: float = 100.0) -> None:
        from rosgraph_msgs.msg import Clock

        from .rosqos import message_class, to_rclpy_qos
        if not rate > 0:
            raise RecordingError(f'rate must be > 0, got {rate}')
        if start < 0 or (duration is not None and duration <= 0):
            raise RecordingError('start must be >= 0 and duration > 0')
        self.node = node
        self.bag = BagReader(path)
        self.rate = rate
        self.loop = loop
        self.topics = select_topics(list(self.bag.topics), topics, exclude)
        # The recording's own /clock goes along with whatever is chosen (nodes on sim time
        # need it), unless excluded or --clock-hz 0.
        if (clock_hz > 0 and CLOCK in self.bag.topics and CLOCK not in self.topics
                and not any(fnmatch.fnmatchcase(CLOCK, p) for p in exclude)):
            self.topics.append(CLOCK)
        self.start_ns = self.bag.start_ns + int(start * 1e9)
        self.stop_ns = (self.bag.end_ns + 1 if duration is None
                        else self.start_ns + int(duration * 1e9))
        if self.start_ns > self.bag.end_ns:
            raise RecordingError(f'--start {start} s is past the end of the recording '
                                 f'({(self.bag.end_ns - self.bag.start_ns) / 1e9:.1f} s)')
        self.publishers = {}
        for t in self.topics:
            info = self.bag.topics[t]
            try:
                cls = message_class(info.msgtype)
            except (ImportError, AttributeError, ValueError):
                raise RecordingError(f'{t}: message type {info.msgtype} is not installed') from None
            qos = to_rclpy_qos(info.qos[0]) if info.qos else 10
            self.publishers[t] = node.create_publisher(cls, t, qos)
        self._clock_msg = Clock
        self.clock_pub = None
        if CLOCK not in self.bag.topics and clock_hz > 0:
            self.clock_pub = node.create_publisher(Clock, CLOCK, 10)
        self.clock_period = 1.0 / clock_hz if clock_hz > 0 else None
        self.stats = ReplayStats()
        self._stop = threading.Event()

    def subscribers_ready(self) -> bool:
        """Every chosen topic but /clock (which few nodes read) has a subscriber."""
        return all(p.get_subscription_count() > 0 for t, p in self.publishers.items()
                   if t != CLOCK)

    def wait(self, seconds: float, until: Callable[[], bool] | None = None) -> bool:
        """Waits (wall time) up to `seconds`, or until `until()` holds; False if stopped."""
        end = time.monotonic() + seconds
        while time.monotonic() < end and not self._stop.is_set():
            if until is not None and until():
                return True
            time.sleep(0.02)
        return not self._stop.is_set()

    def stop(self) -> None:
        self._stop.set()

    def _publish_clock(self, bag_ns: int) -> None:
        from builtin_interfaces.msg import Time
        self.clock_pub.publish(self._clock_msg(
            clock=Time(sec=bag_ns // 1_000_000_000, nanosec=bag_ns % 1_000_000_000)))

    def play(self) -> ReplayStats:
        """Publishes the chosen window (again and again with loop) until done or stop()."""
        while not self._stop.is_set():
            self._play_once()
            self.stats.loops += 1
            if not self.loop:
                break
        return self.stats

    def _play_once(self) -> None:
        t0_wall = time.monotonic()
        t0_bag = self.start_ns
        next_clock = t0_wall

        def wall_of(bag_ns: int) -> float:
            return t0_wall + (bag_ns - t0_bag) / 1e9 / self.rate

        for m in self.bag.messages(self.topics, self.start_ns, self.stop_ns):
            due = wall_of(m.t_ns)
            while True:
                now = time.monotonic()
                if self._stop.is_set():
                    return
                if self.clock_pub is not None and next_clock <= min(now, due):
                    self._publish_clock(t0_bag + int((next_clock - t0_wall) * self.rate * 1e9))
                    next_clock += self.clock_period
                    continue
                if now >= due:
                    break
                wake = due if self.clock_pub is None else min(due, next_clock)
                self._stop.wait(min(max(wake - now, 0.0), 0.1))
            self.publishers[m.topic].publish(m.data)
            self.stats.published += 1


# --- the console script --------------------------------------------------------------------
def parse_args(argv: Sequence[str]) -> argparse.Namespace:
    ap = argparse.ArgumentParser(prog='soccer-replay',
                                 description='Publish a recording with its original timing.')
    ap.add_argument('recording', metavar='DIR', help='the rosbag2 directory')
    ap.add_argument('--rate', type=float, default=1.0, help='speed factor (default 1.0)')
    ap.add_argument('--loop', action='store_true', help='start again at the end')
    ap.add_argument('--topics', nargs='+', metavar='T',
                    help='only these topics (names or glob patterns, e.g. "/camera/*")')
    ap.add_argument('--exclude', nargs='+', default=[], metavar='T',
                    help='not these topics (names or glob patterns)')
    ap.add_argument('--start', type=float, default=0.0, metavar='S',
                    help='begin S seconds after the recording starts')
    ap.add_argument('--duration', type=float, metavar='S', help='play S seconds of it')
    ap.add_argument('--clock-hz', type=float, default=100.0, metavar='HZ',
                    help='rate of the generated /clock when the recording has none '
                         '(0: no /clock; default 100)')
    ap.add_argument('--delay', type=float, default=1.0, metavar='S',
                    help='wait S s after creating the publishers so subscribers can match '
                         '(default 1.0)')
    ap.add_argument('--wait-for-subscribers', action='store_true',
                    help='then also wait (up to 30 s) until every topic has a subscriber')
    return ap.parse_args(list(argv))


_exit_status = 0


class ReplayNode(Node):
    """The console script's node: plays the recording in a thread, ends when it is done."""

    def __init__(self, args: argparse.Namespace, **kwargs) -> None:
        super().__init__(NodeName.REPLAY.value, **kwargs)
        self.args = args
        try:
            self.replayer = Replayer(self, args.recording, rate=args.rate, topics=args.topics,
                                     exclude=args.exclude, start=args.start,
                                     duration=args.duration, loop=args.loop,
                                     clock_hz=args.clock_hz)
        except RecordingError as e:
            raise StartupError(str(e)) from None
        self.get_logger().info(f'replaying {len(self.replayer.topics)} topics of '
                               f'{args.recording} at rate {args.rate}')
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self) -> None:
        global _exit_status
        r = self.replayer
        try:
            if r.wait(self.args.delay):
                if self.args.wait_for_subscribers:
                    r.wait(30.0, r.subscribers_ready)
                r.play()
                r.wait(0.5)  # let the last messages leave before the process ends
        except RecordingError as e:
            _exit_status = 1
            print(f'soccer-replay: {e}', file=sys.stderr, flush=True)
        finally:
            if not r._stop.is_set():
                os.kill(os.getpid(), signal.SIGTERM)  # done: run_node's loop ends cleanly

    def destroy_node(self) -> None:
        self.replayer.stop()
        self._thread.join(timeout=5.0)
        self.get_logger().info(f'published {self.replayer.stats.published} messages')
        super().destroy_node()


def main() -> None:
    from rclpy.utilities import remove_ros_args
    args = parse_args(remove_ros_args(sys.argv)[1:])
    rc = run_node(lambda: ReplayNode(args), prog='soccer-replay')
    sys.exit(rc or _exit_status)
