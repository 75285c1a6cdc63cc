"""`soccer-console`: the live console node. Serves http://host:port/ (default 127.0.0.1:8080).

Thin: every subscription is raw (serialized bytes straight into state.ConsoleState, decoded
only at the page rate), the web server (server.ConsoleServer, aiohttp) runs in its own thread,
and the page's buttons publish /soccer/stop, /sim/pause, /sim/reset and /sim/place_ball.

What costs the stack something is taken only while a page shows it: the camera image, the
vision debug image (vision draws it only while someone listens) and /planner/potential (the
planner reads the potentials out only then). Nothing here subscribes to /clock: match time
comes from the stamps, so the console is the same on sim time, on a replay and on a real field.
"""
from __future__ import annotations

import os
import sys
import threading
import time

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PointStamped, PoseArray
from nav_msgs.msg import OccupancyGrid, Path
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Image
from std_msgs.msg import Bool, Empty, UInt8MultiArray

from soccer_msgs_py import convert, topics
from soccer_msgs_py.geometry import NUM_HOME_ROBOTS
from soccer_msgs_py.node_runner import StartupError, declare, run_node
from soccer_msgs_py.qos import LATCHED, RELIABLE

from .server import ConsoleServer
from .state import IMAGE_TOPICS, STATUS_TOPICS, ConsoleState, Stream

# Best effort matches every publisher; depth 1: only the newest message is ever shown.
LATEST = QoSProfile(depth=1, history=HistoryPolicy.KEEP_LAST,
                    reliability=ReliabilityPolicy.BEST_EFFORT)


class ConsoleNode(Node):
    def __init__(self, **kwargs) -> None:
        super().__init__(topics.NodeName.CONSOLE, **kwargs)
        host = str(declare(self, 'host', topics.CONSOLE_HOST, 'address to serve on (0.0.0.0: all)'))
        port = int(declare(self, 'port', topics.CONSOLE_PORT,
                           'TCP port of the page (0: any free one)'))
        rate = float(declare(self, 'rate', 25.0, 'page frames per second'))
        image_rate = float(declare(self, 'image_rate', 10.0, 'images per second to a page'))
        nice = int(declare(self, 'nice', 10, 'CPU niceness added to this process: the console '
                           'yields the CPU to the stack on a busy machine (0: none)'))
        if not 0 <= port <= 65535:
            raise StartupError(f'port must be 0..65535, got {port}')
        if not (rate > 0 and image_rate > 0):
            raise StartupError('rate and image_rate must be positive')
        if nice > 0:
            os.nice(nice)
        self.state = ConsoleState()
        self._put = self.state.put
        n = NUM_HOME_ROBOTS
        keep = [topics.VISION_HOME, topics.VISION_OPPONENTS, topics.VISION_BALL,
                topics.SIM_GROUND_TRUTH, topics.GAME_SCORE]
        types = {topics.VISION_HOME: PoseArray, topics.VISION_OPPONENTS: PoseArray,
                 topics.VISION_BALL: PointStamped, topics.SIM_GROUND_TRUTH: PoseArray,
                 topics.GAME_SCORE: UInt8MultiArray}
        for t in keep:
            self._raw(types[t], t, LATEST)
        for t in STATUS_TOPICS:
            self._raw(DiagnosticArray, t, LATEST)
        for i in range(n):
            self._raw(Path, topics.robot_path(i), LATEST)
            self._raw(PointStamped, topics.robot_goal(i), LATEST)
            self._raw(UInt8MultiArray, topics.robot_command(i), LATEST)
        for t in (topics.STOP, topics.SIM_PAUSE):   # whoever sets them, the page shows it
            self._raw(Bool, t, LATCHED)
            self._raw(Bool, t, RELIABLE)
        self.stop_pub = self.create_publisher(Bool, topics.STOP, LATCHED)
        self.pause_pub = self.create_publisher(Bool, topics.SIM_PAUSE, LATCHED)
        self.reset_pub = self.create_publisher(Empty, topics.SIM_RESET, RELIABLE)
        self.place_pub = self.create_publisher(PointStamped, topics.SIM_PLACE_BALL, RELIABLE)

        # Streams a page asks for: subscribed and dropped in the executor's thread.
        self._wanted: set[Stream] = set()
        self._wanted_lock = threading.Lock()
        self._stream_subs: dict[Stream, object] = {}
        self.create_timer(0.1, self._apply_streams, clock=Clock(clock_type=ClockType.STEADY_TIME))

        self.server = ConsoleServer(self.state, self, host=host, port=port, rate=rate,
                                    image_rate=image_rate)
        try:
            self.server.start()
        except OSError as e:
            raise StartupError(f'cannot serve on {host}:{port}: {e.strerror or e}') from e
        self.get_logger().info(f'console at {self.server.url}')
        print(f'soccer-console: {self.server.url}', flush=True)

    def _raw(self, msg_type, topic: str, qos: QoSProfile):
        put = self._put
        return self.create_subscription(msg_type, topic,
                                        lambda d, t=topic: put(t, d, time.time()), qos, raw=True)

    # --- the page's controls (the server's thread; rclpy publishers are thread-safe) -----------
    def set_stop(self, value: bool) -> None:
        self.stop_pub.publish(Bool(data=value))
        self.get_logger().info(f'/soccer/stop {value} (console)')

    def set_pause(self, value: bool) -> None:
        self.pause_pub.publish(Bool(data=value))

    def reset(self) -> None:
        self.reset_pub.publish(Empty())

    def place_ball(self, x: float, y: float) -> None:
        self.place_pub.publish(convert.point_to_msg((x, y), convert.ns_to_stamp(0)))

    def streams_changed(self, wanted: set[Stream]) -> None:
        with self._wanted_lock:
            self._wanted = set(wanted)

    def _apply_streams(self) -> None:
        with self._wanted_lock:
            wanted = set(self._wanted)
        for s in Stream:
            sub = self._stream_subs.get(s)
            if s in wanted and sub is None:
                if s is Stream.POTENTIAL:
                    sub = self._raw(OccupancyGrid, topics.PLANNER_POTENTIAL, LATEST)
                else:
                    sub = self._raw(Image, IMAGE_TOPICS[s], LATEST)
                self._stream_subs[s] = sub
            elif s not in wanted and sub is not None:
                self.destroy_subscription(sub)
                del self._stream_subs[s]
        self.state.sim_controls = self.pause_pub.get_subscription_count() > 0

    def destroy_node(self) -> None:
        server = getattr(self, 'server', None)
        if server is not None:
            server.stop()
        super().destroy_node()


def main() -> None:
    sys.exit(run_node(ConsoleNode))
