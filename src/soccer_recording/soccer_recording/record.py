"""soccer-record: every topic (or the named ones) to a rosbag2 MCAP directory.

    soccer-record -o DIR [TOPIC ...] [--no-images | --image-every N] [--compression zstd|lz4|none]
    soccer-record --recover DIR            (after a hard kill: rebuild DIR-recovered)

`Recorder(node, out_dir, ...)` does the work inside any node, so the match runner can record
in its own process; `close()` ends the file.
"""
from __future__ import annotations

import argparse
import contextlib
import os
import queue
import signal
import sys
import threading
import time
from collections.abc import Callable, Sequence
from pathlib import Path

from rclpy.node import Node

from soccer_msgs_py.node_runner import StartupError, run_node
from soccer_msgs_py.topics import RECORD_STATUS, NodeName

from .bagfile import COMPRESSIONS, IMAGE_TYPES, BagWriter, DiskFull, RecordingError, recover

# ROS's own chatter: every node publishes here when it starts; replaying it means nothing.
DEFAULT_EXCLUDE = ('/parameter_events',)
# The recorder's own progress (never recorded): per topic the messages written so far.


def _norm(topic: str) -> str:
    return topic if topic.startswith('/') else '/' + topic


class Recorder:
    """Subscribes (raw CDR) to topics as they appear and writes them to a BagWriter.

    node: any rclpy node (its clock stamps the messages at reception, so use_sim_time gives
    simulated reception times). topics None = every topic on the graph, checked every
    `discovery_period` s. Subscription depth: `depth` for images, 10 x depth for the small
    messages (a 200 Hz /clock fills 100 in half a second of a starved process).
    `on_error(message)` is called once, from the writer thread, when
    writing fails (disk full); the recording is then already closed and readable.

    Callbacks only stamp and queue the bytes; one writer thread compresses and writes, so a
    slow chunk never holds up the executor (and with it the DDS acknowledgements).
    """

    def __init__(self, node, out_dir: str | Path, topics: Sequence[str] | None = None,
                 exclude: Sequence[str] = DEFAULT_EXCLUDE, images: bool = True,
                 image_every: int = 1, compression: str = 'zstd', chunk_seconds: float = 1.0,
                 discovery_period: float = 0.5, depth: int = 100, min_free_mb: float = 50.0,
                 on_error: Callable[[str], None] | None = None,
                 status_topic: str | None = RECORD_STATUS) -> None:
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.clock import Clock, ClockType

        from soccer_msgs_py.qos import RELIABLE
        if image_every < 1:
            raise RecordingError(f'image_every must be >= 1, got {image_every}')
        self.node = node
        self.topics = None if not topics else {_norm(t) for t in topics}
        self.exclude = {_norm(t) for t in exclude}
        if status_topic:
            self.exclude.add(_norm(status_topic))
        self.images = images
        self.image_every = image_every
        self.depth = depth
        self.on_error = on_error
        self.writer = BagWriter(out_dir, compression=compression, chunk_seconds=chunk_seconds,
                                min_free_bytes=int(min_free_mb * 2**20))
        self.path = self.writer.path
        self.error: str | None = None
        self.received: dict[str, int] = {}
        self._subs: dict[str, object] = {}
        self._skipped: set[str] = set()
        self._q: queue.SimpleQueue = queue.SimpleQueue()
        self._stopped = False
        self.max_backlog = 0  # most messages waiting for the writer thread at once
        self._thread = threading.Thread(target=self._write_loop, name='soccer-record-writer',
                                        daemon=True)
        self._thread.start()
        # Discovery and chunk flushing are about the graph and the disk, not the match: they
        # run on the steady clock so they go on while simulated time stands still.
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._timers = [node.create_timer(discovery_period, self.discover, clock=steady),
                        node.create_timer(chunk_seconds, self._flush, clock=steady)]
        self._status_pub = None
        if status_topic:
            self._status_pub = node.create_publisher(DiagnosticArray, status_topic, RELIABLE)
            self._timers.append(node.create_timer(0.5, self.publish_status, clock=steady))
        self.discover()

    # --- graph ---------------------------------------------------------------------------
    def discover(self) -> None:
        """Subscribes to every wanted topic that now has a publisher."""
        if self._stopped:
            return
        for topic, types in self.node.get_topic_names_and_types():
            if topic in self._subs or topic in self._skipped or topic in self.exclude:
                continue
            if self.topics is not None and topic not in self.topics:
                continue
            msgtype = types[0]
            if msgtype in IMAGE_TYPES and not self.images:
                self._skipped.add(topic)
                continue
            pubs = self.node.get_publishers_info_by_topic(topic)
            if not pubs:
                continue  # only subscribers so far: no QoS to match yet
            self._subscribe(topic, msgtype, pubs)

    def _subscribe(self, topic: str, msgtype: str, pubs) -> None:
        from .rosqos import message_class, subscription_qos, to_bag_qos
        try:
            cls = message_class(msgtype)
        except (ImportError, AttributeError, ValueError):
            self.node.get_logger().warning(f'{topic}: type {msgtype} not installed, not recorded')
            self._skipped.add(topic)
            return
        offered = [p.qos_profile for p in pubs]
        h = str(pubs[0].topic_type_hash)
        self._q.put(('add', topic, msgtype, [to_bag_qos(p) for p in offered], cls,
                     h if h.startswith('RIHS01_') else None))
        self.received[topic] = 0
        every = self.image_every if msgtype in IMAGE_TYPES else 1
        self._subs[topic] = self.node.create_subscription(
            cls, topic, lambda data, t=topic, n=every: self._on_message(t, data, n),
            subscription_qos(offered, self.depth if msgtype in IMAGE_TYPES else 10 * self.depth),
            raw=True)

    def publish_status(self) -> None:
        """/record/status: level OK (ERROR after a write error); values = topic: count."""
        from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
        if self._status_pub is None:
            return
        st = self.writer.stats
        d = DiagnosticStatus(name='soccer_record', hardware_id=str(self.path),
                             level=DiagnosticStatus.ERROR if self.error else DiagnosticStatus.OK,
                             message=self.error or f'{st.messages} messages, '
                                                   f'{st.bytes / 2**20:.1f} MB')
        counts = dict(st.per_topic)  # one C-level copy: the writer thread adds topics
        d.values = [KeyValue(key=t, value=str(n)) for t, n in sorted(counts.items())]
        arr = DiagnosticArray(status=[d])
        arr.header.stamp = self.node.get_clock().now().to_msg()
        self._status_pub.publish(arr)

    # --- messages ------------------------------------------------------------------------
    def _on_message(self, topic: str, data: bytes, every: int) -> None:
        if self._stopped:
            return
        self._queue_message(topic, data, every)
        # rclpy's executors take one message per subscription per wait: a 200 Hz /clock then
        # falls behind whenever a wait takes longer than 5 ms, and its publisher's history
        # overflows. Take whatever else this subscription holds right now.
        sub = self._subs.get(topic)
        for _ in range(10 * self.depth if sub is not None else 0):
            try:
                with sub.handle:
                    got = sub.handle.take_message(sub.msg_type, sub.raw)
            except Exception:  # destroyed meanwhile
                return
            if got is None:
                return
            self._queue_message(topic, got[0], every)

    def _queue_message(self, topic: str, data: bytes, every: int) -> None:
        n = self.received[topic]
        self.received[topic] = n + 1
        if n % every:
            return
        self._q.put(('msg', topic, self.node.get_clock().now().nanoseconds, data))
        self.max_backlog = max(self.max_backlog, self._q.qsize())

    def _flush(self) -> None:
        if not self._stopped:
            self._q.put(('flush',))

    def _write_loop(self) -> None:
        w = self.writer
        while True:
            item = self._q.get()
            if item is None:
                return
            try:
                if item[0] == 'msg':
                    w.write(item[1], item[2], item[3])
                elif item[0] == 'add':
                    _, topic, msgtype, qos, cls, rihs01 = item
                    w.add_topic(topic, msgtype, qos, cls=cls, rihs01=rihs01)
                else:
                    w.flush()
            except DiskFull as e:
                return self._stop_on_error(str(e))
            except Exception as e:  # a bug or an odd type: end with a readable file anyway
                with contextlib.suppress(Exception):
                    w.close()
                return self._stop_on_error(f'recording stopped: {type(e).__name__}: {e}')

    def _stop_on_error(self, message: str) -> None:
        self.error = message
        self._stopped = True
        if self.on_error is not None:
            self.on_error(message)
        else:
            self.node.get_logger().error(message)

    def _drop_ros_entities(self) -> None:
        for s in self._subs.values():
            self.node.destroy_subscription(s)
        for t in self._timers:
            self.node.destroy_timer(t)
        if self._status_pub is not None:
            self.node.destroy_publisher(self._status_pub)
        self._subs, self._timers, self._status_pub = {}, [], None

    @property
    def recorded(self) -> dict[str, int]:
        return dict(self.writer.stats.per_topic)

    def close(self) -> None:
        """Stops recording and writes the index and metadata.yaml (idempotent)."""
        self._stopped = True
        self._drop_ros_entities()
        self._q.put(None)
        self._thread.join()
        if not self.writer.closed:
            try:
                self.writer.close()
            except OSError as e:
                self.error = (f'cannot finish {self.path} ({e.strerror or e}): '
                              f'run soccer-record --recover {self.path}')
                raise RecordingError(self.error) from None


# --- the console script --------------------------------------------------------------------
def _number(low: float, strict: bool, kind: type = float):
    """An argparse type: a number above `low` (strict) or at least `low`."""
    def parse(text: str):
        v = kind(text)
        if not (v > low if strict else v >= low):   # NaN fails both
            raise argparse.ArgumentTypeError(f'must be {">" if strict else ">="} {low}, '
                                             f'got {text}')
        return v
    return parse


def parse_args(argv: Sequence[str]) -> argparse.Namespace:
    ap = argparse.ArgumentParser(prog='soccer-record',
                                 description='Record topics to a rosbag2 MCAP directory.')
    ap.add_argument('topics', nargs='*', metavar='TOPIC',
                    help='topics to record (default: every topic, new ones as they appear)')
    ap.add_argument('-o', '--output', metavar='DIR',
                    help='new directory for the recording (default: recording_<date>_<time>)')
    ap.add_argument('--no-images', action='store_true',
                    help='leave out sensor_msgs Image and CompressedImage topics')
    ap.add_argument('--image-every', type=_number(1, False, int), default=1, metavar='N',
                    help='keep one image in N on each image topic (default 1: all)')
    ap.add_argument('--exclude', nargs='+', default=[], metavar='TOPIC',
                    help='topics not to record (besides /parameter_events)')
    ap.add_argument('--compression', choices=COMPRESSIONS, default='zstd',
                    help='MCAP chunk compression (default zstd)')
    ap.add_argument('--chunk-seconds', type=_number(0, True), default=1.0, metavar='S',
                    help='close and flush a chunk at least this often (default 1.0): a hard '
                         'kill loses at most this much')
    ap.add_argument('--min-free-mb', type=_number(0, False), default=50.0, metavar='MB',
                    help='stop cleanly when the disk has less free space (default 50)')
    ap.add_argument('--recover', metavar='DIR',
                    help='rebuild DIR-recovered from a recording whose recorder was killed')
    return ap.parse_args(list(argv))


_exit_status = 0


class RecordNode(Node):
    """The console script's node: a Recorder on the command line's options."""

    def __init__(self, args: argparse.Namespace | None = None, **kwargs) -> None:
        super().__init__(NodeName.RECORD.value, **kwargs)
        args = args or parse_args([])
        out = args.output or time.strftime('recording_%Y%m%d_%H%M%S')
        try:
            self.recorder = Recorder(
                self, out, topics=args.topics, exclude=list(DEFAULT_EXCLUDE) + list(args.exclude),
                images=not args.no_images, image_every=args.image_every,
                compression=args.compression, chunk_seconds=args.chunk_seconds,
                min_free_mb=args.min_free_mb, on_error=self._on_error)
        except RecordingError as e:
            raise StartupError(str(e)) from None
        what = ', '.join(sorted(self.recorder.topics)) if self.recorder.topics else 'all topics'
        self.get_logger().info(f'recording {what} to {self.recorder.path}')

    def _on_error(self, message: str) -> None:
        global _exit_status
        _exit_status = 1
        print(f'soccer-record: {message}', file=sys.stderr, flush=True)
        os.kill(os.getpid(), signal.SIGTERM)  # (from the writer thread) run_node's loop ends

    def destroy_node(self) -> None:
        global _exit_status
        rec = getattr(self, 'recorder', None)
        if rec is not None:
            try:
                rec.close()
            except RecordingError as e:
                _exit_status = 1
                print(f'soccer-record: {e}', file=sys.stderr, flush=True)
            st = rec.writer.stats
            print(f'soccer-record: {st.messages} messages on {len(st.per_topic)} topics, '
                  f'{st.bytes / 2**20:.1f} MB of messages, in {rec.path} (at most '
                  f'{rec.max_backlog} waited for the disk)',
                  file=sys.stderr, flush=True)
        super().destroy_node()


def main() -> None:
    from rclpy.utilities import remove_ros_args
    args = parse_args(remove_ros_args(sys.argv)[1:])
    if args.recover:
        try:
            dst, n = recover(args.recover)
        except RecordingError as e:
            print(f'soccer-record: {e}', file=sys.stderr)
            sys.exit(1)
        print(f'soccer-record: recovered {n} messages into {dst}', file=sys.stderr)
        sys.exit(0)
    rc = run_node(lambda: RecordNode(args), prog='soccer-record')
    sys.exit(rc or _exit_status)
