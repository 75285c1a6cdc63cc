"""`soccer-sim`: the simulator node. Replaces the overhead camera and the robots' radio.

Publishes /clock (while someone listens), /camera/image_raw + /camera/camera_info (25 Hz of
sim time, same stamp), /camera/pose (latched), /sim/ground_truth (with every image, its stamp)
and /game/score, the per-frame ones serialized (soccer_msgs_py.wire.cdr); listens for the RF byte
stream on a TCP port (`rf_port`, for pyserial `socket://` URLs), and with `opponent:=radio`
for the yellow team's on its own port (`rf_port_opponent`). A console's controls:
sim/pause (Bool: true holds sim time), sim/reset (Empty: kick-off formation),
sim/place_ball (PointStamped in field: the ball put there at rest).

Time: the simulator is the clock. Without `lockstep` a steady (wall) timer advances the
world at `real_time_factor`; with `lockstep:=true` nothing moves until `step_frame()` is called
(an in-process runner's handle: one camera period per call). The node's own timer runs on the
steady clock on purpose: it is what makes sim time, so it cannot wait for it.
"""
from __future__ import annotations

import math
import sys
import time

from geometry_msgs.msg import PointStamped, PoseArray, PoseStamped
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import serialize_message
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import CameraInfo, Image
from std_msgs.msg import Bool, Empty, UInt8MultiArray

from soccer_msgs_py import topics
from soccer_msgs_py.camera import DEFAULT_HEIGHT, DEFAULT_RATE_HZ, CameraModel
from soccer_msgs_py.convert import (
    camera_pose_msg,
    camera_to_info,
    image_to_cdr,
    ns_to_stamp,
    poses_to_cdr,
)
from soccer_msgs_py.node_runner import StartupError, declare, run_node
from soccer_msgs_py.qos import LATCHED, RELIABLE, SENSOR_PUB
from soccer_msgs_py.wire import cdr

from .renderer import Renderer
from .rf_receiver import RfServer
from .world import HOME, OPPONENT, OPPONENT_POLICIES, RADIO, SimConfig, SimWorld

# /clock comes in bursts (8 per camera frame in lockstep): keep them all for recorders; a
# best-effort depth-1 subscriber (rclpy's TimeSource) still matches and takes the latest.
CLOCK_PUB = QoSProfile(depth=100, history=HistoryPolicy.KEEP_LAST,
                       reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)
MAX_LAG_WALL_S = 0.25       # wall seconds of backlog before the wall-driven loop stops catching up


class SimNode(Node):
    def __init__(self, **kwargs) -> None:
        super().__init__(topics.NodeName.SIM.value, **kwargs)
        d = SimConfig()
        p = {
            'seed': declare(self, 'seed', 1,
                            'seed of the world (kickoff, opponents) and the noise'),
            'opponent': declare(self, 'opponent', 'chasers',
                                f'opponent policy: {", ".join(OPPONENT_POLICIES)}'),
            'width': declare(self, 'width', 320, 'image width (px)'),
            'height': declare(self, 'height', 240, 'image height (px)'),
            'camera_rate': declare(self, 'camera_rate', DEFAULT_RATE_HZ,
                                   'images per sim second (thesis 1.3: 25)'),
            'camera_height': declare(self, 'camera_height', DEFAULT_HEIGHT,
                                     'camera above the centre spot (m)'),
            'real_time_factor': declare(self, 'real_time_factor', 1.0,
                                        'sim seconds per wall second'),
            'lockstep': declare(self, 'lockstep', False, 'move only when step_frame() is called'),
            'clock_period': declare(self, 'clock_period', 0.005,
                                    'sim seconds between /clock messages'),
            'wall_period': declare(self, 'wall_period', 0.005, 'wall seconds between loop ticks'),
            'start_image_subscribers': declare(self, 'start_image_subscribers', 0,
                'time starts once this many readers of the image are matched'),
            'start_clock_subscribers': declare(self, 'start_clock_subscribers', 0,
                'time starts once this many readers of /clock are matched'),
            'start_timeout': declare(self, 'start_timeout', 30.0,
                'wall seconds to wait for those readers before starting anyway'),
            'rf_host': declare(self, 'rf_host', topics.RF_HOST,
                               'address of the RF receiver socket'),
            'rf_port': declare(self, 'rf_port', topics.RF_PORT,
                               'TCP port of the RF receiver (0: any)'),
            'rf_port_opponent': declare(self, 'rf_port_opponent', topics.RF_PORT_OPPONENT,
                                        "TCP port of the yellow team's RF receiver, with "
                                        'opponent:=radio (0: any)'),
            'top_speed': declare(self, 'top_speed', d.top_speed, 'wheel speed at power 10 (m/s)'),
            'motor_tau': declare(self, 'motor_tau', d.motor_tau, 'motor time constant (s)'),
            'opponent_speed': declare(self, 'opponent_speed', d.opponent_speed,
                                      'opponents top speed / top_speed'),
            'restart_delay': declare(self, 'restart_delay', d.restart_delay,
                                     'goal to ball-on-centre-spot (s)'),
            'kickoff_jitter': declare(self, 'kickoff_jitter', d.kickoff_jitter,
                                      'random kickoff offsets (m)'),
            'free_ball_after': declare(self, 'free_ball_after', d.free_ball_after,
                                       'seconds a ball may stay put before a free ball (0: never)'),
            'noise': declare(self, 'noise', 2.0, 'pixel noise standard deviation (grey levels)'),
            'gain': declare(self, 'gain', 1.0, 'lighting gain'),
            'colour_cast': declare(self, 'colour_cast', [1.0, 1.0, 1.0], 'R, G, B gains'),
            'blur': declare(self, 'blur', 0.0, 'Gaussian blur sigma (px)'),
            'distortion_k1': declare(self, 'distortion_k1', 0.0, 'plumb_bob k1'),
            'distortion_k2': declare(self, 'distortion_k2', 0.0, 'plumb_bob k2'),
            'distortion_p1': declare(self, 'distortion_p1', 0.0, 'plumb_bob p1'),
            'distortion_p2': declare(self, 'distortion_p2', 0.0, 'plumb_bob p2'),
            'distortion_k3': declare(self, 'distortion_k3', 0.0, 'plumb_bob k3'),
        }
        self.params = p
        if p['width'] <= 0 or p['height'] <= 0:
            raise StartupError(f'image size must be positive, got {p["width"]}x{p["height"]}')
        for k in ('start_image_subscribers', 'start_clock_subscribers', 'start_timeout'):
            if p[k] < 0:
                raise StartupError(f'{k} must be >= 0, got {p[k]}')
        for k in ('camera_rate', 'real_time_factor', 'clock_period', 'wall_period',
                  'camera_height'):
            if not p[k] > 0:
                raise StartupError(f'{k} must be positive, got {p[k]}')
        for k in ('rf_port', 'rf_port_opponent'):
            if not 0 <= p[k] <= 65535:
                raise StartupError(f'{k} must be 0..65535, got {p[k]}')
        try:
            cfg = SimConfig(seed=int(p['seed']), opponent=p['opponent'],
                            top_speed=float(p['top_speed']), motor_tau=float(p['motor_tau']),
                            opponent_speed=float(p['opponent_speed']),
                            restart_delay=float(p['restart_delay']),
                            kickoff_jitter=float(p['kickoff_jitter']),
                            free_ball_after=float(p['free_ball_after']))
            distortion = tuple(float(p[f'distortion_{k}'])
                               for k in ('k1', 'k2', 'p1', 'p2', 'k3'))
            self.camera = CameraModel.default(int(p['width']), int(p['height']), distortion,
                                              float(p['camera_height']))
            self.renderer = Renderer(self.camera, noise=float(p['noise']), gain=float(p['gain']),
                                     cast=tuple(float(c) for c in p['colour_cast']),
                                     blur=float(p['blur']), seed=int(p['seed']))
        except ValueError as e:
            raise StartupError(str(e)) from e
        self.world = SimWorld(cfg)
        try:
            self.rf = RfServer(p['rf_host'], int(p['rf_port']))
        except OSError as e:
            raise StartupError(f'cannot listen for RF on {p["rf_host"]}:{p["rf_port"]}: '
                               f'{e.strerror or e}') from e
        self.rf_port = self.rf.port
        # The yellow team's radio (opponent:=radio): the same receiver on its own port, so a
        # frame on one team's port never reaches the other team's robots.
        self.rf_opponent: RfServer | None = None
        self.rf_port_opponent: int | None = None
        if p['opponent'] == RADIO:
            try:
                self.rf_opponent = RfServer(p['rf_host'], int(p['rf_port_opponent']))
            except OSError as e:
                self.rf.close()
                raise StartupError(f'cannot listen for the yellow team\'s RF on {p["rf_host"]}:'
                                   f'{p["rf_port_opponent"]}: {e.strerror or e}') from e
            self.rf_port_opponent = self.rf_opponent.port

        self._frame_ns = int(round(1e9 / p['camera_rate']))
        self._clock_ns = max(1, int(round(p['clock_period'] * 1e9)))
        self._next_frame_ns = self._frame_ns
        self.frames = 0
        self.frames_applied = 0

        self._pub_clock = self.create_publisher(ClockMsg, topics.CLOCK, CLOCK_PUB)
        self._pub_image = self.create_publisher(Image, topics.CAMERA_IMAGE, SENSOR_PUB)
        self._pub_info = self.create_publisher(CameraInfo, topics.CAMERA_INFO, SENSOR_PUB)
        self._pub_truth = self.create_publisher(PoseArray, topics.SIM_GROUND_TRUTH, SENSOR_PUB)
        self._pub_score = self.create_publisher(UInt8MultiArray, topics.GAME_SCORE, LATCHED)
        self._pub_pose = self.create_publisher(PoseStamped, topics.CAMERA_POSE, LATCHED)
        self._pub_pose.publish(camera_pose_msg(self.camera, ns_to_stamp(0)))
        # Every frame's topics go out serialized (soccer_msgs_py.wire.cdr: the same bytes rclpy
        # would make, without building message objects); CameraInfo is serialized once and
        # only its stamp changes.
        self._info_cdr = serialize_message(camera_to_info(self.camera, ns_to_stamp(0)))
        self._publish_clock()
        self._publish_score()
        # Controls: latched pause (a late simulator still gets it), as the bridge takes stop.
        self.paused = False
        for profile in (LATCHED, RELIABLE):
            self.create_subscription(Bool, topics.SIM_PAUSE, self._on_pause, profile)
        self.create_subscription(Empty, topics.SIM_RESET, self._on_reset, RELIABLE)
        self.create_subscription(PointStamped, topics.SIM_PLACE_BALL, self._on_place_ball,
                                 RELIABLE)

        self.lockstep = bool(p['lockstep'])
        self._rtf = float(p['real_time_factor'])
        self._wall0: float | None = None   # set on the first tick (start-up is not lag)
        # Wait for the stack's readers to be matched before time starts: a node on the graph
        # is not yet matched to a publisher made after it, and frames sent before that are
        # lost (a short match would under-count its first seconds).
        self._start_need = (int(p['start_image_subscribers']), int(p['start_clock_subscribers']))
        self._start_timeout = float(p['start_timeout'])
        self._start_deadline: float | None = None
        self._sim0_ns = 0
        self._behind_warned = 0.0
        if not self.lockstep:
            self.create_timer(float(p['wall_period']), self._tick,
                              clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info(
            f'simulating {p["width"]}x{p["height"]} at {p["camera_rate"]:g} Hz, opponent '
            f'{p["opponent"]}, seed {p["seed"]}, RF on {self.rf.host}:{self.rf_port}, '
            + (f'yellow RF on {self.rf.host}:{self.rf_port_opponent}, '
               if self.rf_opponent is not None else '')
            + ('lockstep' if self.lockstep else f'real_time_factor {self._rtf:g}'))

    # --- controls --------------------------------------------------------------------------
    def _on_pause(self, msg: Bool) -> None:
        if bool(msg.data) != self.paused:
            self.get_logger().info('paused' if msg.data else 'resumed')
        self.paused = bool(msg.data)

    def _on_reset(self, _msg: Empty) -> None:
        self.world.kickoff()
        self.get_logger().info('kick-off formation (reset)')

    def _on_place_ball(self, msg: PointStamped) -> None:
        if not (math.isfinite(msg.point.x) and math.isfinite(msg.point.y)):
            return
        self.world.put_ball(msg.point.x, msg.point.y)

    # --- time ------------------------------------------------------------------------------
    def step_frame(self) -> None:
        """Advances one camera period and publishes /clock (every clock_period), then the image,
        camera_info, ground truth and score of the new time."""
        self._advance_to(self._next_frame_ns)
        self._publish_frame()

    def publish_now(self) -> None:
        """/clock and the image, camera_info, ground truth and score of the current time
        again, time not advanced and the frame not counted (a runner's start-up handshake)."""
        self._publish_clock()
        self._publish_frame(count=False)

    def advance_to_ns(self, t_ns: int) -> None:
        """Advances sim time to t_ns (for a runner that slices frames): /clock every
        clock_period, and a camera frame at every frame time reached on the way."""
        while self.world.time_ns < t_ns:
            if t_ns >= self._next_frame_ns:
                self.step_frame()
            else:
                self._advance_to(t_ns)

    def _tick(self) -> None:
        """Wall-driven loop: catch sim time up with the wall clock times real_time_factor."""
        now = time.monotonic()
        if self._wall0 is None:
            if not self._readers_matched(now):
                return
            self._wall0, self._sim0_ns = now, self.world.time_ns
        if self.paused:   # time held: wall time spent paused is not lag
            self._wall0, self._sim0_ns = now, self.world.time_ns
            return
        target = self._sim0_ns + int((now - self._wall0) * self._rtf * 1e9)
        max_lag_ns = int(MAX_LAG_WALL_S * self._rtf * 1e9)
        if target - self.world.time_ns > max_lag_ns:
            # The machine cannot keep up: run at the speed it can instead of piling up lag.
            if now - self._behind_warned > 10.0:
                self._behind_warned = now
                self.get_logger().warning(
                    f'cannot keep real_time_factor {self._rtf:g}: running slower than asked')
            target = self.world.time_ns + max_lag_ns
            self._wall0 = now
            self._sim0_ns = target
        self.advance_to_ns(target)

    def readers(self) -> tuple[int, int]:
        """Subscriptions matched to (the camera image, /clock)."""
        return self._pub_image.get_subscription_count(), self._pub_clock.get_subscription_count()

    def _readers_matched(self, now: float) -> bool:
        if self._start_deadline is None:
            self._start_deadline = now + self._start_timeout
        have = self.readers()
        if all(h >= n for h, n in zip(have, self._start_need)):
            return True
        if now >= self._start_deadline:
            self.get_logger().warning(
                f'starting without all readers: image {have[0]}/{self._start_need[0]}, '
                f'/clock {have[1]}/{self._start_need[1]} after {self._start_timeout:g} s')
            return True
        return False

    def _advance_to(self, t_ns: int) -> None:
        """Steps the world to t_ns in clock periods, applying RF frames at their arrival time
        (both teams' in time order when the yellow team is on its radio)."""
        w = self.world
        while w.time_ns < t_ns:
            end = min(t_ns, (w.time_ns // self._clock_ns + 1) * self._clock_ns)
            self.rf.poll(w.time)
            due = [(t, HOME, f) for t, f in self.rf.due(end / 1e9)]
            if self.rf_opponent is not None:
                self.rf_opponent.poll(w.time)
                due += [(t, OPPONENT, f) for t, f in self.rf_opponent.due(end / 1e9)]
                due.sort(key=lambda d: d[0])
            for t, team, f in due:
                w.advance_to_ns(min(end, int(math.ceil(t * 1e9))))
                w.receive_frame(f.robot, f.way, f.power, team)
                self.frames_applied += 1
            w.advance_to_ns(end)
            self._publish_clock()

    # --- output ----------------------------------------------------------------------------
    def _publish_clock(self) -> None:
        # Volatile: a message nobody is matched to yet reaches nobody (an in-process runner
        # sets its nodes' clocks itself, so there it often has no reader).
        if self._pub_clock.get_subscription_count() > 0:
            self._pub_clock.publish(cdr.encode_clock(cdr.ns_to_stamp(self.world.time_ns)))

    def _publish_frame(self, count: bool = True) -> None:
        w = self.world
        ns = w.time_ns
        if count:
            self._next_frame_ns = ns + self._frame_ns
        rgb = self.renderer.render(w)
        self._pub_image.publish(image_to_cdr(rgb, ns))
        self._pub_info.publish(cdr.with_stamp(self._info_cdr, cdr.ns_to_stamp(ns)))
        bx, by = w.ball_position
        poses = [(bx, by, 0.0)]
        poses += [(r.x, r.y, r.theta) for r in w.home_poses()]
        poses += [(r.x, r.y, r.theta) for r in w.opponent_poses()]
        self._pub_truth.publish(poses_to_cdr(poses, ns))
        self._publish_score()
        self.frames += count

    def _publish_score(self) -> None:
        h, o = self.world.score
        self._pub_score.publish(cdr.encode_uint8_multi_array(bytes([min(h, 255), min(o, 255)])))

    def destroy_node(self) -> None:
        for name in ('rf', 'rf_opponent'):
            rf = getattr(self, name, None)
            if rf is not None:
                rf.close()
        super().destroy_node()


def main() -> None:
    sys.exit(run_node(SimNode))
