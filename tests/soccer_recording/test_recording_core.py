"""Recording core (no nodes): the MCAP bag writer, readers, recovery, disk full, rendering.

Every bag written here is read back by two independent readers: rosbags' rosbag2 Reader and
the `mcap` library; message payloads are rclpy's own CDR, compared byte for byte and decoded
again with rclpy.
"""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import cv2
import numpy as np
import pytest
from geometry_msgs.msg import PointStamped, PoseStamped
from mcap.reader import make_reader
from rclpy.serialization import deserialize_message, serialize_message
from recordings import TYPES, image_msg, match_messages, write_bag
from std_msgs.msg import UInt8MultiArray

from soccer_msgs_py.convert import sec_to_stamp
from soccer_recording.bagfile import BagReader, BagWriter, DiskFull, RecordingError, recover
from soccer_recording.replay import select_topics

PY = sys.executable


def read_mcap(path: Path) -> list[tuple[str, str, int, bytes]]:
    """(topic, schema name, log time, data) of every message, with the mcap library."""
    (f,) = path.glob('*.mcap')
    with open(f, 'rb') as fh:
        r = make_reader(fh)
        return [(ch.topic, sc.name, m.log_time, m.data) for sc, ch, m in r.iter_messages()]


# --- writer / readers ---------------------------------------------------------------------
@pytest.mark.parametrize('compression', ['zstd', 'lz4', 'none'])
def test_bag_round_trip_both_readers(tmp_path, compression):
    msgs = match_messages(1.0) + [('/camera/image_raw', 1_000_000_000_000 + 2 * 10**9 + i,
                                   image_msg(i)) for i in range(8)]
    msgs.sort(key=lambda m: m[1])
    bag = tmp_path / 'bag'
    datas = write_bag(bag, msgs, compression)
    assert (bag / 'metadata.yaml').exists()

    r = BagReader(bag)
    got = list(r.messages())
    assert [(m.topic, m.t_ns) for m in got] == [(t, ns) for t, ns, _ in msgs]
    for m, (_, _, msg), data in zip(got, msgs, datas):
        assert m.msgtype == TYPES[type(msg)]
        assert m.data == data
        assert deserialize_message(m.data, type(msg)) == msg
    assert r.message_count == len(msgs)

    via_mcap = read_mcap(bag)
    assert [(t, ns) for t, _, ns, _ in via_mcap] == [(t, ns) for t, ns, _ in msgs]
    assert [d for _, _, _, d in via_mcap] == datas
    assert all(s == TYPES[type(msg)] for (_, s, _, _), (_, _, msg) in zip(via_mcap, msgs))
    (f,) = bag.glob('*.mcap')
    with open(f, 'rb') as fh:
        summary = make_reader(fh).get_summary()
    want = '' if compression == 'none' else compression
    assert summary.chunk_indexes and {c.compression for c in summary.chunk_indexes} == {want}
    schema = next(s for s in summary.schemas.values() if s.name == 'sensor_msgs/msg/Image')
    assert schema.encoding == 'ros2msg' and b'uint8[] data' in schema.data
    ch = next(c for c in summary.channels.values() if c.topic == '/camera/image_raw')
    assert ch.message_encoding == 'cdr'


def test_offered_qos_and_type_hash_in_metadata(tmp_path):
    from rosbags.interfaces import (
        Qos,
        QosDurability,
        QosHistory,
        QosLiveliness,
        QosReliability,
        QosTime,
    )
    inf = QosTime(2147483647, 4294967295)
    q = Qos(QosHistory.KEEP_LAST, 1, QosReliability.RELIABLE, QosDurability.TRANSIENT_LOCAL,
            inf, inf, QosLiveliness.AUTOMATIC, inf, False)
    w = BagWriter(tmp_path / 'b')
    w.add_topic('/camera/pose', 'geometry_msgs/msg/PoseStamped', [q])
    w.write('/camera/pose', 5, serialize_message(PoseStamped()))
    w.close()
    r = BagReader(tmp_path / 'b')
    assert r.topics['/camera/pose'].qos == [q]
    text = (tmp_path / 'b' / 'metadata.yaml').read_text()
    # The hash rclpy itself reports for this type (independent of rosbags' typestore).
    assert 'RIHS01_' in text and 'transient_local' in text


def test_writer_refuses_existing_dir_and_bad_compression(tmp_path):
    (tmp_path / 'x').mkdir()
    with pytest.raises(RecordingError, match='exists'):
        BagWriter(tmp_path / 'x')
    with pytest.raises(RecordingError, match='compression'):
        BagWriter(tmp_path / 'y', compression='gzip')


def test_chunks_are_closed_by_time(tmp_path):
    """Small messages: without the time rule rosbags would keep them all in one 1 MiB chunk."""
    now = [0.0]
    w = BagWriter(tmp_path / 'b', chunk_seconds=1.0, clock=lambda: now[0])
    w.add_topic('/c', 'std_msgs/msg/UInt8MultiArray')
    for i in range(30):
        now[0] = i * 0.25
        w.write('/c', i, serialize_message(UInt8MultiArray(data=bytes([i]))))
    w.close()
    with open(next((tmp_path / 'b').glob('*.mcap')), 'rb') as fh:
        chunks = make_reader(fh).get_summary().chunk_indexes
    assert len(chunks) >= 7  # one per simulated second (7.25 s), the last closed by close()


# --- hard kill, truncation, corruption --------------------------------------------------
KILL_SCRIPT = textwrap.dedent('''
    import sys
    from rclpy.serialization import serialize_message
    from std_msgs.msg import UInt8MultiArray
    from soccer_recording.bagfile import BagWriter
    w = BagWriter(sys.argv[1], chunk_seconds=1e9)
    w.add_topic('/c', 'std_msgs/msg/UInt8MultiArray')
    n = 0
    for k in range(int(sys.argv[2])):
        w.write('/c', n, serialize_message(UInt8MultiArray(data=n.to_bytes(4, 'little'))))
        n += 1
    w.flush()
    for k in range(int(sys.argv[3])):
        w.write('/c', n, serialize_message(UInt8MultiArray(data=n.to_bytes(4, 'little'))))
        n += 1
    print('ready', flush=True)
    sys.stdin.read()
''')


def test_hard_kill_loses_only_the_open_chunk_and_recover_gets_the_rest(tmp_path):
    bag = tmp_path / 'bag'
    p = subprocess.Popen([PY, '-c', KILL_SCRIPT, str(bag), '500', '40'], stdin=subprocess.PIPE,
                         stdout=subprocess.PIPE, text=True)
    assert p.stdout.readline().strip() == 'ready'
    p.send_signal(signal.SIGKILL)
    p.wait(timeout=30)
    with pytest.raises(RecordingError, match='recover'):
        BagReader(bag)
    rec = subprocess.run([str(Path(PY).parent / 'soccer-record'), '--recover', str(bag)],
                         capture_output=True, text=True, timeout=60)
    assert rec.returncode == 0 and 'recovered 500 messages' in rec.stderr, rec.stderr
    dst = bag.with_name('bag-recovered')
    got = [int.from_bytes(deserialize_message(m.data, UInt8MultiArray).data, 'little')
           for m in BagReader(dst).messages()]
    assert got == list(range(500))


def test_truncated_file_is_a_clear_error_and_recovers_a_prefix(tmp_path):
    bag = tmp_path / 'bag'
    msgs = [('/camera/image_raw', i, image_msg(i)) for i in range(20)]
    datas = write_bag(bag, msgs)
    (f,) = bag.glob('*.mcap')
    data = f.read_bytes()
    f.write_bytes(data[:len(data) // 2])
    with pytest.raises(RecordingError, match='truncated or corrupt') as e:
        BagReader(bag)
    assert '\n' not in str(e.value)
    (bag / 'metadata.yaml').unlink()
    dst, n = recover(bag)
    got = list(BagReader(dst).messages())
    assert 0 < n == len(got) < 20
    assert [m.data for m in got] == datas[:n]


def test_corrupt_chunk_is_a_clear_error(tmp_path):
    bag = tmp_path / 'bag'
    write_bag(bag, [('/camera/image_raw', i, image_msg(i)) for i in range(12)])
    (f,) = bag.glob('*.mcap')
    data = bytearray(f.read_bytes())
    mid = len(data) // 3
    data[mid:mid + 4000] = os.urandom(4000)
    f.write_bytes(bytes(data))
    with pytest.raises(RecordingError) as e:
        r = BagReader(bag)
        list(r.messages())
    assert 'corrupt' in str(e.value) and '\n' not in str(e.value)


def test_missing_and_non_recordings(tmp_path):
    with pytest.raises(RecordingError, match='no recording'):
        BagReader(tmp_path / 'nothing')
    (tmp_path / 'empty').mkdir()
    with pytest.raises(RecordingError, match='not a recording'):
        BagReader(tmp_path / 'empty')
    (tmp_path / 'f.mcap').write_bytes(b'junk')
    with pytest.raises(RecordingError, match='is a file'):
        BagReader(tmp_path / 'f.mcap')


# --- disk full ----------------------------------------------------------------------------
FULL_SCRIPT = textwrap.dedent('''
    import resource, signal, sys
    from rclpy.serialization import serialize_message
    from std_msgs.msg import UInt8MultiArray
    from soccer_recording.bagfile import BagWriter, DiskFull
    import numpy as np
    w = BagWriter(sys.argv[1], compression='none', min_free_bytes=0)
    w.add_topic('/c', 'std_msgs/msg/UInt8MultiArray')
    # The file may not grow past 5 MB: writes then fail with EFBIG, as on a full disk.
    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
    resource.setrlimit(resource.RLIMIT_FSIZE, (5 * 2**20, 5 * 2**20))
    for n in range(10**6):
        payload = n.to_bytes(4, 'little') + np.random.default_rng(n).bytes(100_000)
        try:
            w.write('/c', n, serialize_message(UInt8MultiArray(data=payload)))
        except DiskFull as e:
            print(n, e, flush=True)
            break
''')


def test_full_disk_ends_with_a_readable_file_and_a_clear_message(tmp_path):
    bag = tmp_path / 'bag'
    p = subprocess.run([PY, '-c', FULL_SCRIPT, str(bag)], capture_output=True, text=True,
                       timeout=120)
    assert p.returncode == 0, p.stderr
    attempted, message = p.stdout.split(' ', 1)
    assert 'disk full' in message and 'readable' in message and 'Traceback' not in p.stderr
    r = BagReader(bag)
    got = [deserialize_message(m.data, UInt8MultiArray).data for m in r.messages()]
    ids = [int.from_bytes(bytes(d[:4]), 'little') for d in got]
    assert len(ids) > 10 and ids == list(range(len(ids))) and len(ids) <= int(attempted)
    assert r.message_count == len(ids)  # the index agrees with the messages kept
    via_mcap = read_mcap(bag)
    assert len(via_mcap) == len(ids)


def test_low_free_space_stops_cleanly(tmp_path):
    free = [10**12]
    w = BagWriter(tmp_path / 'b', min_free_bytes=100 * 2**20, free_bytes=lambda p: free[0])
    w.add_topic('/camera/image_raw', 'sensor_msgs/msg/Image')
    with pytest.raises(DiskFull, match='disk almost full'):
        for i in range(100):
            w.write('/camera/image_raw', i, serialize_message(image_msg(i)))
            if i == 10:
                free[0] = 50 * 2**20
    assert w.closed
    r = BagReader(tmp_path / 'b')
    assert 10 < r.message_count == len(list(r.messages())) < 100


# --- replay topic selection ----------------------------------------------------------------
def test_select_topics():
    have = ['/camera/image_raw', '/camera/camera_info', '/vision/ball', '/rosout', '/clock']
    assert select_topics(have, None) == ['/camera/camera_info', '/camera/image_raw', '/clock',
                                         '/vision/ball']
    assert select_topics(have, ['/camera/*']) == ['/camera/camera_info', '/camera/image_raw']
    assert select_topics(have, None, ['/vision/*', '/clock']) == ['/camera/camera_info',
                                                                 '/camera/image_raw']
    with pytest.raises(RecordingError, match='no topic /planner'):
        select_topics(have, ['/camera/*', '/planner/*'])
    with pytest.raises(RecordingError, match='no topic left'):
        select_topics(have, ['/clock'], ['/clock'])


# --- rendering ----------------------------------------------------------------------------
def red_centroid(rgb: np.ndarray) -> tuple[float, float]:
    from soccer_recording.topdown import LEGEND_PX
    rgb = rgb[:-LEGEND_PX]   # the legend's red ball is not the ball
    mask = (rgb[..., 0] > 180) & (rgb[..., 1] < 80) & (rgb[..., 2] < 80)
    ys, xs = np.nonzero(mask)
    assert len(xs) > 5
    return float(xs.mean()), float(ys.mean())


def count_video_frames(path: Path) -> int:
    cap = cv2.VideoCapture(str(path))
    n = 0
    while cap.read()[0]:
        n += 1
    cap.release()
    return n


def test_render_mp4_gif_png(tmp_path):
    from soccer_recording.video import render
    bag = tmp_path / 'match'
    write_bag(bag, match_messages(2.0))
    # Frames at 0, 1/fps, ..., up to the last message (2.0 s + the score's 4 us): floor(2 fps)+1
    assert render(bag, tmp_path / 'm.mp4', fps=20, progress=False) == 41
    assert count_video_frames(tmp_path / 'm.mp4') == 41
    assert render(bag, tmp_path / 'm.gif', fps=5, progress=False) == 11
    ok, anim = cv2.imreadanimation(str(tmp_path / 'm.gif'))
    assert ok and len(anim.frames) == 11
    # The ball moves 0.2 m/s along +x: between 0.5 s and 1.5 s it moves 0.2 m = 60 px at
    # 300 px/m, to the right, and not up or down.
    render(bag, tmp_path / 'a.png', start=0.5, px_per_m=300, progress=False)
    render(bag, tmp_path / 'b.png', start=1.5, px_per_m=300, progress=False)
    a = cv2.imread(str(tmp_path / 'a.png'))[..., ::-1]
    b = cv2.imread(str(tmp_path / 'b.png'))[..., ::-1]
    (xa, ya), (xb, yb) = red_centroid(a), red_centroid(b)
    assert xb - xa == pytest.approx(60, abs=2) and yb == pytest.approx(ya, abs=1)
    # Home robot 1 is at (-0.2, -0.3), 0.4 m below the ball's y = 0.1: 120 px lower; its blue
    # centre is there.
    # centre is there (its heading line, white, covers the top of the patch: 3 px allowed).
    bx = xa + (-0.2 - (-0.2 + 0.2 * 0.5)) * 300
    by = ya + 0.4 * 300
    x0, y0 = int(bx) - 15, int(by) - 15
    win = a[y0:y0 + 31, x0:x0 + 31].astype(int)
    ys, xs = np.nonzero((win[..., 2] > 180) & (win[..., 0] < 80) & (win[..., 1] < 100))
    assert len(xs) > 20
    assert x0 + xs.mean() == pytest.approx(bx, abs=3) and y0 + ys.mean() == pytest.approx(by, abs=3)


def test_render_image_source_one_frame_per_image(tmp_path):
    from soccer_recording.video import render
    bag = tmp_path / 'cam'
    write_bag(bag, [('/camera/image_raw', i * 40_000_000, image_msg(i, 64, 48)) for i in range(7)])
    out = tmp_path / 'cam.mp4'
    assert render(bag, out, source='/camera/image_raw', progress=False) == 7
    assert count_video_frames(out) == 7
    with pytest.raises(RecordingError, match='no topic /vision/debug_image'):
        render(bag, tmp_path / 'x.mp4', source='/vision/debug_image', progress=False)


# --- regression comparison ------------------------------------------------------------------
def test_regression_compare_finds_differences_and_missing(tmp_path):
    from soccer_recording.regression import compare

    def balls(values):
        out = []
        for k, x in values:
            m = PointStamped()
            m.header.stamp = sec_to_stamp(k * 0.04)
            m.point.x, m.point.y = x, float('nan')
            out.append(('/vision/ball', 10**9 + k * 40_000_000 + 7, m))
        return out
    write_bag(tmp_path / 'old', balls([(k, 0.1 * k) for k in range(10)]))
    # Received at other times (pairing is by stamp), frame 3 missing, frame 6 different.
    new = [(k, 0.1 * k + (0.5 if k == 6 else 0.0)) for k in range(10) if k != 3]
    write_bag(tmp_path / 'new', [(t, ns + 12345, m) for t, ns, m in balls(new)])
    write_bag(tmp_path / 'same', balls([(k, 0.1 * k) for k in range(10)]))
    (d,) = compare(str(tmp_path / 'old'), str(tmp_path / 'new'), ['/vision/ball'])
    assert (d.compared, d.only_old, d.only_new) == (9, 1, 0)
    assert d.different == [pytest.approx(6 * 0.04)] and not d.ok
    (same,) = compare(str(tmp_path / 'old'), str(tmp_path / 'same'), ['/vision/ball'])
    assert same.ok and same.compared == 10  # NaN equals NaN


def test_render_h264_with_trail_goal_mark_and_legend(tmp_path):
    import av

    from soccer_msgs_py.colors import PAINT
    from soccer_recording.topdown import HEADER_PX, LEGEND_PX, TRAIL_COLOUR
    from soccer_recording.video import render
    bag = tmp_path / 'match'
    msgs = match_messages(2.0)    # its score goes 1:0 at 1 s; the simulator sends 0:0 first
    write_bag(bag, [('/game/score', msgs[0][1] + 10, UInt8MultiArray(data=bytes([0, 0])))]
              + msgs)
    render(bag, tmp_path / 'm.mp4', fps=10, progress=False)
    with av.open(str(tmp_path / 'm.mp4')) as c:      # what browsers play
        assert c.streams.video[0].codec_context.name == 'h264'
        assert c.streams.video[0].codec_context.pix_fmt == 'yuv420p'

    def frame(t: float) -> np.ndarray:
        out = tmp_path / f'f{t}.png'
        render(bag, out, start=t, progress=False)
        return cv2.imread(str(out))[..., ::-1].astype(int)

    def near(img: np.ndarray, colour, tol: int = 20) -> np.ndarray:
        return (np.abs(img - np.array(colour)).max(axis=2) <= tol)

    first, before, after = frame(0.0), frame(0.5), frame(1.2)
    red_centroid(first)                               # the first frame has the ball already
    # The ball's last second trails behind it (it moves along +x: to its left).
    bx, by = red_centroid(after)
    ys, xs = np.nonzero(near(after[:-LEGEND_PX], TRAIL_COLOUR))
    assert len(xs) > 20 and xs.max() < bx and abs(ys.mean() - by) < 3
    # The home goal at 1.0 s is captioned in the home colour for a while, not before it.
    band = (slice(HEADER_PX, HEADER_PX + 30), slice(first.shape[1] // 3, 2 * first.shape[1] // 3))
    assert near(after[band], PAINT['blue'], 40).sum() > 30
    assert near(before[band], PAINT['blue'], 40).sum() == 0
    # The legend band says whose colour is whose.
    assert near(first[-LEGEND_PX:], PAINT['blue'], 10).sum() > 20
    assert near(first[-LEGEND_PX:], PAINT['yellow'], 10).sum() > 20
