"""soccer-render: a recording to a video (H.264 MP4 through PyAV), a GIF or one PNG frame.

    soccer-render DIR -o match.mp4 [--fps 25] [--start S] [--duration S]
    soccer-render DIR -o match.gif            (10 fps, half size by default)
    soccer-render DIR -o frame.png --start 12 (one frame)
    soccer-render DIR -o debug.mp4 --source /vision/debug_image

The default source is a top-down drawing (topdown.py) of /sim/ground_truth (or, without it,
the /vision/* topics) with /robot_N/path, the labels, roles and behaviours from
/strategy/status, each robot's last /robot_N/command, the ball's trail, /game/score with each
goal marked, the time and a legend, sampled at --fps over the recording from its first pose
(no empty first frame). With --source TOPIC every image of that topic is
one frame. No rclpy: messages are decoded with rosbags' typestore.
"""
from __future__ import annotations

import argparse
import math
import re
import sys
import time
from collections.abc import Iterator, Sequence
from pathlib import Path

import cv2
import numpy as np

from soccer_msgs_py import topics as names
from soccer_msgs_py.camera import DEFAULT_RATE_HZ

from .bagfile import BagReader, RecordingError
from .topdown import MatchState, TopDown

# Recorded topics have their fully qualified names.
TRUTH = names.absolute(names.SIM_GROUND_TRUTH)
VISION = tuple(names.absolute(t) for t in (names.VISION_HOME, names.VISION_OPPONENTS,
                                           names.VISION_BALL))
STATUS = names.absolute(names.STRATEGY_STATUS)
SCORE = names.absolute(names.GAME_SCORE)
PATH_RE = re.compile(r'^/robot_(\d+)/path$')
COMMAND_RE = re.compile(r'^/robot_(\d+)/command$')
TRAIL_S = 1.0           # the ball's trail: where it was over the last second
ROBOT_RE = re.compile(r'robot_(\d+)')
STATE_TOPICS = (TRUTH, *VISION, STATUS, SCORE, names.CLOCK)


def _xy(p) -> tuple[float, float] | None:
    return (p.x, p.y) if math.isfinite(p.x) and math.isfinite(p.y) else None


def _yaw(q) -> float:
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def _pose(p) -> tuple[float, float, float] | None:
    xy = _xy(p.position)
    return None if xy is None else (xy[0], xy[1], _yaw(p.orientation))


def _stamp(h) -> float:
    return h.stamp.sec + h.stamp.nanosec * 1e-9


class Timeline:
    """Folds a recording's messages into MatchState, one message at a time."""

    def __init__(self, bag: BagReader) -> None:
        self.bag = bag
        self.truth = TRUTH in bag.topics
        self.state = MatchState(source='ground truth' if self.truth else 'vision')
        self.has_sim_time = self.truth or names.CLOCK in bag.topics
        self._trail: list[tuple[float, tuple[float, float]]] = []   # (time, ball)

    def topics(self) -> list[str]:
        wanted = [t for t in self.bag.topics
                  if t in STATE_TOPICS or PATH_RE.match(t) or COMMAND_RE.match(t)]
        if self.truth:
            wanted = [t for t in wanted if t not in VISION]
        return wanted

    def apply(self, topic: str, msg, t_ns: int) -> None:
        s = self.state
        if not self.has_sim_time:
            s.time = (t_ns - self.bag.start_ns) / 1e9
        if topic == TRUTH:
            poses = msg.poses
            s.ball = _xy(poses[0].position) if poses else None
            s.home = [_pose(p) for p in poses[1:4]] + [None] * max(0, 4 - len(poses))
            s.opponents = [xy for p in poses[4:7] if (xy := _xy(p.position)) is not None]
            s.time = _stamp(msg.header)
        elif topic == VISION[0]:
            s.home = ([_pose(p) for p in msg.poses[:3]] + [None] * 3)[:3]
            s.time = _stamp(msg.header)
        elif topic == VISION[1]:
            s.opponents = [xy for p in msg.poses if (xy := _xy(p.position)) is not None]
        elif topic == VISION[2]:
            s.ball = _xy(msg.point)
        elif topic == names.CLOCK and not self.truth:
            s.time = msg.clock.sec + msg.clock.nanosec * 1e-9
        elif topic == SCORE:
            d = list(msg.data)
            if len(d) >= 2:
                new = (int(d[0]), int(d[1]))
                if s.score is not None and s.time is not None:
                    for team, k in (('home', 0), ('opponent', 1)):
                        for _ in range(max(0, new[k] - s.score[k])):
                            at = self._trail[-1][1] if self._trail else None
                            s.goals.append({'team': team, 'time': s.time, 'at': at})
                s.score = new
        elif topic == STATUS:
            for st in msg.status:
                m = ROBOT_RE.search(st.hardware_id) or ROBOT_RE.search(st.name)
                if m:
                    kv = {v.key.lower(): v.value for v in st.values}
                    s.roles[int(m.group(1))] = ' '.join(
                        x for x in (kv.get('label', ''), kv.get('role', '')) if x)
                    s.behaviours[int(m.group(1))] = kv.get('behaviour', '')
        elif (m := PATH_RE.match(topic)):
            s.paths[int(m.group(1))] = [(p.pose.position.x, p.pose.position.y) for p in msg.poses]
        elif (m := COMMAND_RE.match(topic)):
            d = list(msg.data)
            if len(d) == 2:
                s.commands[int(m.group(1))] = (int(d[0]), int(d[1]))
        if topic in (TRUTH, VISION[2]) and s.ball is not None and s.time is not None:
            self._trail.append((s.time, s.ball))
            while self._trail and self._trail[0][0] < s.time - TRAIL_S:
                self._trail.pop(0)
            s.trail = [xy for _, xy in self._trail[:-1]]


def topdown_frames(bag: BagReader, fps: float, start: float = 0.0,
                   duration: float | None = None) -> tuple[int, Iterator[MatchState]]:
    """(frame count, states): the state at t0 + k/fps for k = 0..n-1, where t0 is the first
    message of a drawn topic (plus start) and n = floor((t_end - t0) * fps) + 1."""
    tl = Timeline(bag)
    topics = tl.topics()
    if not topics:
        raise RecordingError(f'{bag.path} has nothing to draw (no {TRUTH}, /vision/* or paths)')
    # From the first pose: a frame before it would show an empty field.
    poses = [t for t in topics if t in (TRUTH, VISION[0])] or topics
    first = next(iter(bag.messages(poses)))
    t0 = first.t_ns + int(start * 1e9)
    last = max(bag.end_ns, t0)
    if duration is not None:
        last = min(last, t0 + int(duration * 1e9))
    n = int(math.floor((last - t0) / 1e9 * fps + 1e-9)) + 1

    def gen() -> Iterator[MatchState]:
        msgs = bag.messages(topics)
        pending = next(msgs, None)
        for k in range(n):
            t = t0 + int(round(k * 1e9 / fps))
            while pending is not None and pending.t_ns <= t:
                tl.apply(pending.topic, bag.deserialize(pending), pending.t_ns)
                pending = next(msgs, None)
            yield tl.state
    return n, gen()


def image_to_rgb(msg) -> np.ndarray:
    """sensor_msgs Image (rosbags object) -> HxWx3 RGB uint8."""
    h, w, enc = msg.height, msg.width, msg.encoding.lower()
    data = np.frombuffer(bytes(msg.data) if not isinstance(msg.data, np.ndarray) else msg.data,
                         np.uint8)
    if enc in ('rgb8', 'bgr8'):
        img = data.reshape(h, msg.step)[:, :w * 3].reshape(h, w, 3)
        return img[..., ::-1].copy() if enc == 'bgr8' else img
    if enc in ('mono8', '8uc1'):
        return np.repeat(data.reshape(h, msg.step)[:, :w, None], 3, axis=2)
    raise RecordingError(f'cannot render image encoding {msg.encoding!r}')


def image_frames(bag: BagReader, topic: str, start: float = 0.0,
                 duration: float | None = None) -> tuple[int, Iterator[np.ndarray]]:
    if topic not in bag.topics:
        raise RecordingError(f'the recording has no topic {topic}')
    t0 = bag.start_ns + int(start * 1e9)
    t1 = None if duration is None else t0 + int(duration * 1e9)
    if start or duration:
        n = sum(1 for _ in bag.messages([topic], t0, t1))
    else:
        n = bag.topics[topic].count
    return n, (image_to_rgb(bag.deserialize(m)) for m in bag.messages([topic], t0, t1))


class VideoOut:
    """MP4 (H.264 by PyAV's libx264, yuv420p, moov atom first: browsers play it), GIF
    (OpenCV's animation writer, frames kept in memory) or PNG."""

    def __init__(self, path: Path, fps: float, scale: float = 1.0) -> None:
        self.path, self.fps, self.scale = path, fps, scale
        self.kind = path.suffix.lower().lstrip('.')
        if self.kind not in ('mp4', 'gif', 'png'):
            raise RecordingError(f'output must end in .mp4, .gif or .png, got {path.name}')
        if not path.parent.is_dir():
            raise RecordingError(f'no directory {path.parent} for {path.name}')
        self._vw = None
        self._frames: list[np.ndarray] = []
        self.count = 0

    def write(self, rgb: np.ndarray) -> None:
        if self.scale != 1.0:
            h, w = rgb.shape[:2]
            size = (max(2, int(w * self.scale) // 2 * 2), max(2, int(h * self.scale) // 2 * 2))
            rgb = cv2.resize(rgb, size, interpolation=cv2.INTER_AREA)
        if self.kind == 'mp4':
            self._write_h264(rgb)
            self.count += 1
            return
        bgr = np.ascontiguousarray(rgb[..., ::-1])
        if self.kind == 'gif':
            self._frames.append(bgr)
        elif self.count == 0 and not cv2.imwrite(str(self.path), bgr):
            raise RecordingError(f'OpenCV cannot write {self.path}')
        self.count += 1

    def _write_h264(self, rgb: np.ndarray) -> None:
        from fractions import Fraction

        import av
        if self._vw is None:
            h, w = rgb.shape[:2]
            try:
                self._vw = av.open(str(self.path), 'w', options={'movflags': 'faststart'})
            except OSError as e:
                raise RecordingError(f'cannot write {self.path}: {e}') from e
            rate = Fraction(self.fps).limit_denominator(1000)
            self._stream = self._vw.add_stream('libx264', rate=rate)
            self._stream.width, self._stream.height = w + w % 2, h + h % 2
            self._stream.pix_fmt = 'yuv420p'
            self._stream.options = {'crf': '23', 'preset': 'veryfast'}
        h, w = rgb.shape[:2]
        if (w % 2, h % 2) != (0, 0):   # yuv420p wants even sides
            rgb = np.pad(rgb, ((0, h % 2), (0, w % 2), (0, 0)), mode='edge')
        frame = av.VideoFrame.from_ndarray(np.ascontiguousarray(rgb), format='rgb24')
        for packet in self._stream.encode(frame):
            self._vw.mux(packet)

    def close(self) -> None:
        if self._vw is not None:
            for packet in self._stream.encode():   # the encoder's last frames
                self._vw.mux(packet)
            self._vw.close()
        if self.kind == 'gif' and self._frames:
            anim = cv2.Animation()
            anim.frames = self._frames
            anim.durations = [int(round(1000 / self.fps))] * len(self._frames)
            if not cv2.imwriteanimation(str(self.path), anim):
                raise RecordingError(f'OpenCV cannot write {self.path}')


class Progress:
    """A one-line progress bar on stderr (redrawn at most 5 times a second)."""

    def __init__(self, total: int, enabled: bool = True) -> None:
        self.total, self.enabled, self._last = max(total, 1), enabled, 0.0

    def update(self, done: int, final: bool = False) -> None:
        now = time.monotonic()
        if not self.enabled or (not final and now - self._last < 0.2):
            return
        self._last = now
        frac = min(done / self.total, 1.0)
        bar = '#' * int(frac * 30)
        print(f'\rsoccer-render [{bar:<30}] {frac:4.0%} {done}/{self.total} frames',
              end='\n' if final else '', file=sys.stderr, flush=True)


def render(recording: str | Path, output: str | Path, source: str = 'topdown',
           fps: float | None = None, scale: float | None = None, start: float = 0.0,
           duration: float | None = None, px_per_m: float = 300.0,
           progress: bool = True) -> int:
    """Renders and returns the number of frames written."""
    output = Path(output)
    kind = output.suffix.lower()
    fps = (10.0 if kind == '.gif' else DEFAULT_RATE_HZ) if fps is None else fps
    scale = (0.5 if kind == '.gif' else 1.0) if scale is None else scale
    if not (fps > 0 and scale > 0 and px_per_m > 0):   # (0 is no default: NaN fails too)
        raise RecordingError(f'fps, scale and px_per_m must be > 0, got {fps}, {scale}, '
                             f'{px_per_m}')
    if not start >= 0 or (duration is not None and not duration > 0):
        raise RecordingError(f'start must be >= 0 and duration > 0, got {start}, {duration}')
    bag = BagReader(recording)
    length = (bag.end_ns - bag.start_ns) * 1e-9
    if start > length:
        bag.close()
        raise RecordingError(f'--start {start:g} s is past the end of the recording '
                             f'({length:.3f} s long)')
    out = VideoOut(output, fps, scale)
    if source == 'topdown':
        n, states = topdown_frames(bag, fps, start, duration)
        drawer = TopDown(px_per_m)
        frames = (drawer.draw(s) for s in states)
    else:
        n, frames = image_frames(bag, source, start, duration)
    if kind == '.png':
        n = 1
    bar = Progress(n, progress)
    try:
        for frame in frames:
            out.write(frame)
            if out.count >= n:
                break
            bar.update(out.count)
    finally:
        out.close()
        bar.update(out.count, final=True)
        bag.close()
    return out.count


def _positive(text: str) -> float:
    v = float(text)
    if not v > 0:   # NaN too
        raise argparse.ArgumentTypeError(f'must be > 0, got {text}')
    return v


def _not_negative(text: str) -> float:
    v = float(text)
    if not v >= 0:
        raise argparse.ArgumentTypeError(f'must be >= 0, got {text}')
    return v


def parse_args(argv: Sequence[str]) -> argparse.Namespace:
    ap = argparse.ArgumentParser(prog='soccer-render',
                                 description='Render a recording to MP4, GIF or PNG.')
    ap.add_argument('recording', metavar='DIR')
    ap.add_argument('-o', '--output', required=True, metavar='FILE',
                    help='FILE.mp4, FILE.gif or FILE.png (one frame, at --start)')
    ap.add_argument('--source', default='topdown', metavar='TOPDOWN|TOPIC',
                    help='"topdown" (default) or an image topic, e.g. /vision/debug_image')
    ap.add_argument('--fps', type=_positive, help='frames per second (default 25, GIF 10)')
    ap.add_argument('--scale', type=_positive, help='size factor (default 1, GIF 0.5)')
    ap.add_argument('--start', type=_not_negative, default=0.0, metavar='S', help='skip S seconds')
    ap.add_argument('--duration', type=_positive, metavar='S', help='render S seconds')
    ap.add_argument('--px-per-m', type=_positive, default=300.0,
                    help='top-down scale (default 300)')
    ap.add_argument('--no-progress', action='store_true', help='no progress bar')
    return ap.parse_args(list(argv))


def main(argv: Sequence[str] | None = None) -> None:
    args = parse_args(sys.argv[1:] if argv is None else argv)
    try:
        n = render(args.recording, args.output, args.source, args.fps, args.scale, args.start,
                   args.duration, args.px_per_m, progress=not args.no_progress)
    except RecordingError as e:
        print(f'soccer-render: {e}', file=sys.stderr)
        sys.exit(1)
    except KeyboardInterrupt:
        print(f'\nsoccer-render: interrupted; {args.output} holds the frames so far',
              file=sys.stderr)
        sys.exit(130)
    print(f'soccer-render: wrote {n} frames to {args.output}', file=sys.stderr)
    sys.exit(0)
