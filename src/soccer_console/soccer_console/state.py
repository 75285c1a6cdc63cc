"""The console's core (no rclpy): the stack's latest messages in, the page's JSON out.

The node hands every message over serialized, as it came (`put(topic, data, wall)`: a dict
store, nothing decoded), so a callback costs the console microseconds whatever the rate.
Decoding happens only when a page asks for a frame (`frame(now)`, at the page rate), and only
for what changed since the last one. Images are JPEG-compressed at their own, lower, rate
(`ImageThrottle`).

Times: `wall` is the console's time.time() when a message arrived (ages, staleness); match
time is the newest image stamp (ground truth or vision), which is simulated time with the
simulator and with soccer-replay, and wall time on a real field (then shown from the first
stamp seen).
"""
from __future__ import annotations

import enum
import math
import struct
import threading
from collections import deque
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from soccer_msgs_py import convert, topics
from soccer_msgs_py.geometry import FIELD, NUM_HOME_ROBOTS, quaternion_to_yaw
from soccer_msgs_py.wire import cdr

TRAIL_LENGTH = 25            # ball positions kept for its trail (one a page frame: 1 s)
STALE_AFTER_S = 2.5          # a */status older than this is drawn red (/rf/status comes at 1 Hz)
EPOCH_STAMP_S = 1e8          # stamps beyond this are wall time (a real field), not sim time
FREE_BALL_JUMP_M = 0.05      # a ball that jumps this far in one frame was put somewhere
SPOT_TOLERANCE_M = 0.002
LEVELS = ('OK', 'WARN', 'ERROR', 'STALE')

# The statuses of INTERFACES.md and this stack's debug ones; shown in this order.
STATUS_TOPICS = (topics.VISION_STATUS, topics.PLANNER_STATUS, topics.STRATEGY_STATUS,
                 topics.RF_STATUS, topics.RECORD_STATUS)


class Stream(enum.StrEnum):
    """What a page may ask for besides the field (each costs the stack or the console)."""
    CAMERA = 'camera'
    DEBUG = 'debug'
    POTENTIAL = 'potential'


IMAGE_TOPICS = {Stream.CAMERA: topics.CAMERA_IMAGE, Stream.DEBUG: topics.VISION_DEBUG_IMAGE}


def free_ball_spots() -> tuple[tuple[float, float], ...]:
    """The simulator referee's free-ball spots (soccer_sim.world.free_ball_spots): the
    centres of the field's quarters."""
    hl, hw = FIELD.half_length, FIELD.half_width
    return tuple((sx * hl / 2.0, sy * hw / 2.0) for sx in (-1.0, 1.0) for sy in (-1.0, 1.0))


def _finite(*v: float) -> bool:
    return all(math.isfinite(x) for x in v)


def _r(v: float, nd: int = 3) -> float:
    return round(float(v), nd)


def _yaw(p: tuple[float, ...]) -> float:
    return quaternion_to_yaw(p[3], p[4], p[5], p[6])


@dataclass
class _Msg:
    data: bytes
    wall: float
    seq: int


@dataclass
class EventLog:
    """Goals (from /game/score changes) and free balls (a ground-truth ball that jumps onto a
    free-ball spot), each with the match time it was seen at."""
    events: list[dict] = field(default_factory=list)
    score: tuple[int, int] | None = None
    last_ball: tuple[float, float] | None = None

    def on_score(self, score: tuple[int, int], t: float | None) -> None:
        if self.score is not None:
            for team, i in (('home', 0), ('opponent', 1)):
                for _ in range(max(0, score[i] - self.score[i])):
                    self.events.append({'kind': 'goal', 'team': team, 'time': t})
        self.score = score

    def on_truth_ball(self, xy: tuple[float, float], t: float | None) -> None:
        last, self.last_ball = self.last_ball, xy
        if last is None or math.dist(last, xy) < FREE_BALL_JUMP_M:
            return
        for s in free_ball_spots():
            if math.dist(s, xy) <= SPOT_TOLERANCE_M:
                self.events.append({'kind': 'free_ball', 'time': t,
                                    'from': [_r(last[0]), _r(last[1])], 'to': [s[0], s[1]]})
                return


class ConsoleState:
    """Latest serialized message per topic; `frame()` turns them into the page's state."""

    def __init__(self, robots: int = NUM_HOME_ROBOTS, stale_after: float = STALE_AFTER_S) -> None:
        self.robots = robots
        self.stale_after = stale_after
        self._lock = threading.Lock()
        self._latest: dict[str, _Msg] = {}
        self._seq = 0
        self._done: dict[str, int] = {}         # topic -> seq decoded into the cache
        self._cache: dict[str, Any] = {}
        self._trail: deque[list[float]] = deque(maxlen=TRAIL_LENGTH)
        self.events = EventLog()
        self._first_stamp_s: float | None = None
        self.command_walls: dict[int, float] = {}
        self.sim_controls = False                # the node sets it: a simulator takes them
        self._command_topics = {topics.robot_command(i): i for i in range(robots)}

    # --- in (any thread) ---------------------------------------------------------------------
    def put(self, topic: str, data: bytes, wall: float) -> None:
        with self._lock:
            self._seq += 1
            self._latest[topic] = _Msg(data, wall, self._seq)
            i = self._command_topics.get(topic)
            if i is not None:
                self.command_walls[i] = wall

    def latest(self, topic: str) -> tuple[bytes, float, int] | None:
        with self._lock:
            m = self._latest.get(topic)
        return None if m is None else (m.data, m.wall, m.seq)

    # --- out ---------------------------------------------------------------------------------
    def frame(self, now: float) -> dict:
        """The page's state: the field, per robot, the match, the nodes. Called from one thread."""
        with self._lock:
            latest = dict(self._latest)
            cmd_walls = dict(self.command_walls)
        out: dict[str, Any] = {'type': 'state', 'wall': now}
        truth_new = self._is_new_in(latest, topics.SIM_GROUND_TRUTH)
        truth = self._dec(latest, topics.SIM_GROUND_TRUTH, cdr.decode_pose_array)
        home = self._dec(latest, topics.VISION_HOME, convert.cdr_to_home)
        opp = self._dec(latest, topics.VISION_OPPONENTS, cdr.decode_pose_array)
        ball_new = self._is_new_in(latest, topics.VISION_BALL)
        ball = self._dec(latest, topics.VISION_BALL, convert.cdr_to_ball)

        stamps = [cdr.stamp_to_ns(truth[0]) if truth else None, home[0] if home else None]
        stamp_ns = max((s for s in stamps if s is not None), default=None)
        t = self._match_time(stamp_ns)
        out['stamp_ns'] = stamp_ns
        out['vision_stamp_ns'] = home[0] if home else None   # may lag the ground truth a frame
        out['time'] = None if t is None else _r(t, 2)

        # Field.
        out['home'] = []
        if home:
            for i, r in enumerate(home[1][:self.robots]):
                out['home'].append({'id': i, 'seen': r.active,
                                    'x': _r(r.x) if r.active else None,
                                    'y': _r(r.y) if r.active else None,
                                    'th': _r(r.theta) if r.active else None})
        out['opponents'] = []
        if opp:
            for p in opp[2]:
                if _finite(p[0], p[1]):
                    ident = p[3:7] == (0.0, 0.0, 0.0, 1.0)   # heading not seen
                    out['opponents'].append([_r(p[0]), _r(p[1]), None if ident else _r(_yaw(p))])
        out['ball'] = None
        if ball and ball[1].active:
            out['ball'] = [_r(ball[1].x), _r(ball[1].y)]
            if ball_new:
                self._trail.append(out['ball'])
        out['trail'] = list(self._trail)
        out['paths'], out['goals'] = {}, {}
        for i in range(self.robots):
            p = self._dec(latest, topics.robot_path(i), convert.cdr_to_path)
            if p is not None:
                out['paths'][str(i)] = [[_r(x), _r(y)] for x, y in p[1]]
            g = self._dec(latest, topics.robot_goal(i), convert.cdr_to_point)
            if g is not None:
                out['goals'][str(i)] = None if g[1] is None else [_r(g[1][0]), _r(g[1][1])]
        out['truth'] = None
        if truth:
            poses = truth[2]
            n = self.robots
            out['truth'] = {
                'ball': [_r(poses[0][0]), _r(poses[0][1])] if poses else None,
                'home': [[_r(p[0]), _r(p[1]), _r(_yaw(p))] for p in poses[1:1 + n]],
                'opponents': [[_r(p[0]), _r(p[1]), _r(_yaw(p))] for p in poses[1 + n:]],
            }
            if truth_new and poses and _finite(poses[0][0], poses[0][1]):
                self.events.on_truth_ball((poses[0][0], poses[0][1]), t)

        # Match.
        score = self._dec(latest, topics.GAME_SCORE, cdr.decode_uint8_multi_array)
        if score is not None and len(score[2]) >= 2:
            sc = (score[2][0], score[2][1])
            if sc != self.events.score:
                self.events.on_score(sc, t)
            out['score'] = list(sc)
        else:
            out['score'] = None
        out['events'] = self.events.events[-20:]

        # Per robot: what the strategy made of it, its command, the link.
        strat = self._dec(latest, topics.STRATEGY_STATUS, cdr.decode_diagnostic_array)
        rf = self._dec(latest, topics.RF_STATUS, cdr.decode_diagnostic_array)
        strat_by = {s.name: dict(s.values) for s in strat[2]} if strat else {}
        rf_vals = dict(rf[2][0].values) if rf and rf[2] else {}
        out['strategy'] = strat_by.get('strategy', {})
        out['robots'] = []
        for i in range(self.robots):
            s = strat_by.get(f'strategy/robot_{i}', {})
            c = self._dec(latest, topics.robot_command(i), convert.cdr_to_command_bytes)
            cmd = list(c[:2]) if c is not None and len(c) >= 2 else None
            age = now - cmd_walls[i] if i in cmd_walls else None
            out['robots'].append({
                'id': i, 'label': s.get('label', ''), 'role': s.get('role', ''),
                'behaviour': s.get('behaviour', ''), 'command': cmd,
                'command_age': None if age is None else _r(age, 3),
                'air_age_ms': _num(rf_vals.get(f'robot_{i}_age_median_ms')),
                'live': rf_vals.get(f'robot_{i}_live')})
        out['rf'] = {'link_use': _num(rf_vals.get('link_use')),
                     'connected': rf_vals.get('connected'),
                     'stopped': rf_vals.get('stopped'),
                     'refresh_max_ms': _num(rf_vals.get('refresh_max_ms'))}

        # Nodes.
        out['nodes'] = [self._node_status(latest, tp, now) for tp in STATUS_TOPICS]

        # Controls.
        stop = self._dec(latest, topics.STOP, _decode_bool)
        pause = self._dec(latest, topics.SIM_PAUSE, _decode_bool)
        out['stop'] = bool(stop) if stop is not None else False
        out['paused'] = bool(pause) if pause is not None else False
        out['sim'] = self.sim_controls
        return out

    def potential(self) -> dict | None:
        """/planner/potential for the page's heat map, or None (none yet, or not new)."""
        with self._lock:
            latest = dict(self._latest)
        if not self._is_new_in(latest, topics.PLANNER_POTENTIAL):
            return None
        g = self._dec(latest, topics.PLANNER_POTENTIAL, cdr.decode_occupancy_grid)
        if g is None:
            return None
        _, _, info, cells = g
        return {'type': 'potential', 'width': info.width, 'height': info.height,
                'origin': [_r(info.origin[0]), _r(info.origin[1])],
                'resolution': float(info.resolution),
                'data': cells.astype(np.int16).tolist()}

    # --- helpers ---------------------------------------------------------------------------
    def _dec(self, latest: dict, topic: str, decode) -> Any:
        m = latest.get(topic)
        if m is None:
            return None
        if self._done.get(topic) != m.seq:
            try:
                self._cache[topic] = decode(m.data)
            except (ValueError, IndexError, struct.error, UnicodeDecodeError):  # shown as missing
                self._cache[topic] = None
            self._done[topic] = m.seq
        return self._cache.get(topic)

    def _is_new_in(self, latest: dict, topic: str) -> bool:
        m = latest.get(topic)
        return m is not None and self._done.get(topic) != m.seq

    def _match_time(self, stamp_ns: int | None) -> float | None:
        if stamp_ns is None:
            return None
        s = stamp_ns / 1e9
        if self._first_stamp_s is None:
            self._first_stamp_s = s
        return s - self._first_stamp_s if self._first_stamp_s > EPOCH_STAMP_S else s

    def _node_status(self, latest: dict, topic: str, now: float) -> dict:
        m = latest.get(topic)
        out = {'topic': topic, 'level': None, 'message': 'not seen', 'age': None}
        if m is None:
            return out
        d = self._dec(latest, topic, cdr.decode_diagnostic_array)
        age = now - m.wall
        out['age'] = _r(age, 2)
        if d is None or not d[2]:
            out['level'], out['message'] = 'ERROR', 'undecodable'
        else:
            worst = max(s.level for s in d[2])
            out['level'] = LEVELS[min(worst, 2)]
            out['message'] = '; '.join(f'{s.name}: {s.message}' for s in d[2][:4])
        if age > self.stale_after:
            out['level'] = 'STALE'
        return out


def _num(v: str | None) -> float | None:
    try:
        x = float(v) if v is not None else math.nan
    except ValueError:
        return None
    return x if math.isfinite(x) else None


def _decode_bool(data: bytes) -> bool:
    """std_msgs/Bool serialized: the encapsulation header, then one byte."""
    if len(data) < 5:
        raise ValueError('short Bool')
    return data[4] != 0


class ImageThrottle:
    """JPEG of the newest image of a topic, at most `rate` a second, only when new."""

    def __init__(self, rate: float, quality: int = 70, max_width: int = 640) -> None:
        self.period = 1.0 / rate if rate > 0 else math.inf
        self.quality = quality
        self.max_width = max_width
        self._last_wall = -math.inf
        self._last_seq = -1

    def take(self, latest: tuple[bytes, float, int] | None, now: float
             ) -> tuple[dict, bytes] | None:
        """(header, jpeg) when a new image is due, else None. The header has the image's
        stamp and the wall time it reached the console (the page measures its delay)."""
        if latest is None or now - self._last_wall < self.period:
            return None
        data, wall, seq = latest
        if seq == self._last_seq:
            return None
        self._last_wall, self._last_seq = now, seq
        jpeg, w, h = encode_jpeg(data, self.quality, self.max_width)
        stamp = cdr.stamp_to_ns(cdr.header_stamp(data))
        return {'stamp_ns': stamp, 'received': wall, 'width': w, 'height': h}, jpeg


def encode_jpeg(image_cdr: bytes, quality: int = 70, max_width: int = 640
                ) -> tuple[bytes, int, int]:
    """A serialized rgb8/bgr8 Image as JPEG bytes (halved while wider than max_width)."""
    import cv2
    _, _fields, rgb = convert.cdr_to_image(image_cdr)
    bgr = rgb[:, :, ::-1]    # cdr_to_image gives RGB whatever the encoding
    while bgr.shape[1] > max_width:
        bgr = bgr[::2, ::2]
    ok, buf = cv2.imencode('.jpg', np.ascontiguousarray(bgr),
                           [cv2.IMWRITE_JPEG_QUALITY, int(quality)])
    if not ok:
        raise ValueError('JPEG encoding failed')
    return buf.tobytes(), bgr.shape[1], bgr.shape[0]


def pack_binary(kind: str, header: dict, payload: bytes) -> bytes:
    """One binary WebSocket message: a 4-byte big-endian length, a JSON header (with `kind`),
    then the payload (a JPEG)."""
    import json
    head = json.dumps({'kind': kind, **header}, separators=(',', ':')).encode()
    return len(head).to_bytes(4, 'big') + head + payload


def geometry_message() -> dict:
    """What the page draws to scale (sent once per connection)."""
    from soccer_msgs_py.geometry import BALL, COVER
    return {'type': 'geometry', 'length': FIELD.length, 'width': FIELD.width,
            'goal_width': FIELD.goal_width, 'goal_depth': FIELD.goal_depth,
            'robot_radius': COVER.body_size / 2.0, 'cover_radius': COVER.cover_diameter / 2.0,
            'ball_radius': BALL.radius, 'robots': NUM_HOME_ROBOTS,
            'free_ball_spots': [list(s) for s in free_ball_spots()]}
