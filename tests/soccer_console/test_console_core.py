"""The console's core without rclpy: serialized messages in, the page's state out."""
from __future__ import annotations

import json
import math

import cv2
import numpy as np
import pytest

from soccer_console.state import (
    STATUS_TOPICS,
    ConsoleState,
    ImageThrottle,
    Stream,
    encode_jpeg,
    free_ball_spots,
    pack_binary,
)
from soccer_msgs_py import convert, topics
from soccer_msgs_py.types import Ball, Command, RobotPose
from soccer_msgs_py.wire import cdr

S = 1_000_000_000


def _status(name: str, level: int, message: str, values=()) -> bytes:
    return cdr.encode_diagnostic_array((1, 0), '', [cdr.StatusFields(level, name, message, '',
                                                                     list(values))])


def _truth(ball, home, opponents, ns: int) -> bytes:
    return convert.poses_to_cdr([(ball[0], ball[1], 0.0)] + list(home) + list(opponents), ns)


def test_field_robots_ball_paths_goals_from_serialized_messages():
    st = ConsoleState()
    home = [RobotPose(0.1, 0.2, 0.5), RobotPose(), RobotPose(-0.3, 0.0, -1.0)]
    st.put(topics.VISION_HOME, convert.home_to_cdr(home, 3 * S), 10.0)
    st.put(topics.VISION_OPPONENTS, convert.opponents_to_cdr([(0.5, -0.1)], 3 * S), 10.0)
    st.put(topics.VISION_BALL, convert.ball_to_cdr(Ball(0.25, 0.05), 3 * S), 10.0)
    st.put(topics.robot_path(0), convert.path_to_cdr([(0.1, 0.2), (0.2, 0.2)], 3 * S), 10.0)
    st.put(topics.robot_goal(0), convert.point_to_cdr((0.7, 0.1), 3 * S), 10.0)
    st.put(topics.robot_goal(1), convert.point_to_cdr(None, 3 * S), 10.0)
    f = st.frame(10.5)
    assert f['time'] == 3.0
    assert [(r['id'], r['seen']) for r in f['home']] == [(0, True), (1, False), (2, True)]
    assert f['home'][0]['x'] == 0.1 and f['home'][0]['th'] == pytest.approx(0.5, abs=1e-3)
    assert f['home'][1]['x'] is None
    assert f['opponents'] == [[0.5, -0.1, None]]   # identity orientation: heading not seen
    assert f['ball'] == [0.25, 0.05]
    assert f['paths'] == {'0': [[0.1, 0.2], [0.2, 0.2]]}
    assert f['goals'] == {'0': [0.7, 0.1], '1': None}
    assert f['truth'] is None
    json.dumps(f, allow_nan=False)   # what the server sends


def test_ball_trail_grows_with_new_balls_only_and_is_bounded():
    st = ConsoleState()
    for k in range(40):
        st.put(topics.VISION_BALL, convert.ball_to_cdr(Ball(0.01 * k, 0.0), k * S // 25), 0.0)
        st.frame(0.0)
        st.frame(0.0)             # no new ball: the trail does not grow
    f = st.frame(0.0)
    assert len(f['trail']) == 25
    assert f['trail'][-1] == [0.39, 0.0] and f['trail'][0] == [0.15, 0.0]


def test_robot_rows_label_role_behaviour_command_age_and_link():
    st = ConsoleState()
    strat = cdr.encode_diagnostic_array((2, 0), '', [
        cdr.StatusFields(0, 'strategy', 'play', 'strategy', [('state', 'play')]),
        cdr.StatusFields(0, 'strategy/robot_1', 'N1 Forward Shoot', 'robot_1',
                         [('label', 'N1'), ('role', 'Forward'), ('behaviour', 'Shoot')])])
    st.put(topics.STRATEGY_STATUS, strat, 100.0)
    st.put(topics.robot_command(1), convert.command_to_cdr(Command(8, 7)), 100.0)
    st.put(topics.RF_STATUS, _status('rf_bridge', 0, '240 B/s', [
        ('link_use', '0.970'), ('robot_1_age_median_ms', '18.0'), ('connected', 'True'),
        ('robot_1_live', 'True'), ('refresh_max_ms', 'nan')]), 100.0)
    f = st.frame(100.25)
    r1 = f['robots'][1]
    assert (r1['label'], r1['role'], r1['behaviour']) == ('N1', 'Forward', 'Shoot')
    assert r1['command'] == [8, 7] and r1['command_age'] == pytest.approx(0.25)
    assert r1['air_age_ms'] == 18.0
    assert f['robots'][0]['command'] is None and f['robots'][0]['label'] == ''
    assert f['rf']['link_use'] == 0.97 and f['rf']['refresh_max_ms'] is None
    assert f['strategy'] == {'state': 'play'}


def test_node_status_levels_and_stale_ones():
    st = ConsoleState(stale_after=2.0)
    st.put(topics.VISION_STATUS, _status('soccer_vision', 0, 'ok'), 50.0)
    st.put(topics.PLANNER_STATUS, _status('planner/robot_0', 1, 'no path'), 51.5)
    st.put(topics.RF_STATUS, b'\x00\x01\x00\x00\x05', 51.5)   # does not decode
    nodes = {n['topic']: n for n in st.frame(52.5)['nodes']}
    assert list(nodes) == list(STATUS_TOPICS)
    assert nodes[topics.VISION_STATUS]['level'] == 'STALE'     # 2.5 s old
    assert nodes[topics.PLANNER_STATUS]['level'] == 'WARN'
    assert 'no path' in nodes[topics.PLANNER_STATUS]['message']
    assert nodes[topics.RF_STATUS]['level'] == 'ERROR'
    assert nodes[topics.RECORD_STATUS]['level'] is None        # never seen: not red
    st.put(topics.VISION_STATUS, _status('soccer_vision', 0, 'ok'), 52.4)
    assert {n['topic']: n for n in st.frame(52.5)['nodes']}[topics.VISION_STATUS]['level'] == 'OK'


def test_goals_from_score_changes_and_free_balls_from_ground_truth():
    st = ConsoleState()
    home = [(-0.7, 0.0, 0.0), (-0.3, 0.2, 0.0), (-0.3, -0.2, 0.0)]
    opp = [(0.7, 0.0, math.pi), (0.3, 0.2, math.pi), (0.3, -0.2, math.pi)]
    score = [0, 0]

    def at(t: float, ball) -> dict:
        st.put(topics.SIM_GROUND_TRUTH, _truth(ball, home, opp, int(t * S)), t)
        st.put(topics.GAME_SCORE, cdr.encode_uint8_multi_array(bytes(score)), t)
        return st.frame(t)

    at(1.0, (0.80, 0.05))
    score[0] = 1
    f = at(1.04, (0.93, 0.05))
    assert f['events'] == [{'kind': 'goal', 'team': 'home', 'time': 1.04}]
    assert f['score'] == [1, 0]
    assert f['truth']['ball'] == [0.93, 0.05] and len(f['truth']['home']) == 3
    # The ball back on the centre spot is a restart, not a free ball.
    assert len(at(2.04, (0.0, 0.0))['events']) == 1
    at(12.0, (-0.84, -0.64))                     # stuck in a corner ...
    spot = free_ball_spots()[0]
    assert spot == (-0.45, -0.35)
    f = at(12.04, spot)                          # ... then on its quarter's spot
    assert f['events'][-1] == {'kind': 'free_ball', 'time': 12.04, 'from': [-0.84, -0.64],
                               'to': [-0.45, -0.35]}
    f = at(12.08, (spot[0] + 0.01, spot[1]))     # rolling off the spot: nothing new
    assert len(f['events']) == 2


def test_stop_and_pause_state_and_wall_stamps_shown_from_the_first():
    st = ConsoleState()
    f = st.frame(0.0)
    assert f['stop'] is False and f['paused'] is False and f['time'] is None
    st.put(topics.STOP, b'\x00\x01\x00\x00\x01', 0.0)
    st.put(topics.SIM_PAUSE, b'\x00\x01\x00\x00\x00', 0.0)
    wall_ns = 1_797_000_000 * S
    st.put(topics.VISION_HOME, convert.home_to_cdr([RobotPose()] * 3, wall_ns), 0.0)
    f = st.frame(0.0)
    assert f['stop'] is True and f['paused'] is False
    assert f['time'] == 0.0
    st.put(topics.VISION_HOME, convert.home_to_cdr([RobotPose()] * 3, wall_ns + 5 * S), 0.0)
    assert st.frame(0.0)['time'] == 5.0


def test_potential_only_when_new():
    st = ConsoleState()
    assert st.potential() is None
    grid = np.arange(12, dtype=np.int8).reshape(3, 4)
    info = cdr.GridInfo((0, 0), 0.45, 4, 3, (-0.9, -0.7, 0.0, 0.0, 0.0, 0.0, 1.0))
    st.put(topics.PLANNER_POTENTIAL, cdr.encode_occupancy_grid((0, 0), 'field', info, grid), 0.0)
    p = st.potential()
    assert (p['width'], p['height'], p['origin']) == (4, 3, [-0.9, -0.7])
    assert p['data'] == list(range(12))
    assert st.potential() is None


def _image_cdr(rgb: np.ndarray, ns: int) -> bytes:
    return convert.image_to_cdr(rgb, ns)


def test_image_throttle_new_images_at_most_at_its_rate_and_jpeg_keeps_the_picture():
    rgb = np.zeros((240, 320, 3), np.uint8)
    rgb[:, :160] = (200, 30, 30)          # left half red
    rgb[:, 160:] = (20, 40, 220)          # right half blue
    st = ConsoleState()
    th = ImageThrottle(rate=10.0)
    st.put(topics.CAMERA_IMAGE, _image_cdr(rgb, 7 * S), 5.0)
    head, jpeg = th.take(st.latest(topics.CAMERA_IMAGE), 5.01)
    assert head == {'stamp_ns': 7 * S, 'received': 5.0, 'width': 320, 'height': 240}
    back = cv2.imdecode(np.frombuffer(jpeg, np.uint8), cv2.IMREAD_COLOR)[:, :, ::-1]
    assert np.abs(back[120, 80].astype(int) - (200, 30, 30)).max() < 12
    assert np.abs(back[120, 240].astype(int) - (20, 40, 220)).max() < 12
    assert th.take(st.latest(topics.CAMERA_IMAGE), 5.5) is None          # not new
    st.put(topics.CAMERA_IMAGE, _image_cdr(rgb, 8 * S), 5.52)
    assert th.take(st.latest(topics.CAMERA_IMAGE), 5.05) is None         # too soon
    assert th.take(st.latest(topics.CAMERA_IMAGE), 5.53)[0]['stamp_ns'] == 8 * S


def test_wide_images_are_halved_and_binary_messages_carry_a_json_header():
    jpeg, w, h = encode_jpeg(_image_cdr(np.zeros((480, 1280, 3), np.uint8), 0), max_width=640)
    assert (w, h) == (640, 240)
    msg = pack_binary(Stream.CAMERA.value, {'stamp_ns': 3}, jpeg)
    n = int.from_bytes(msg[:4], 'big')
    assert json.loads(msg[4:4 + n]) == {'kind': 'camera', 'stamp_ns': 3}
    assert msg[4 + n:] == jpeg


def test_the_foxglove_layout_names_only_the_stacks_topics():
    from importlib import resources

    from soccer_msgs_py.geometry import NUM_HOME_ROBOTS
    layout = json.loads((resources.files('soccer_console') / 'foxglove_layout.json').read_text())
    # A layout names topics as recorded: fully qualified, in the root namespace.
    names = [v for k, v in vars(topics).items()
             if k.isupper() and isinstance(v, str) and '/' in v]
    for i in range(NUM_HOME_ROBOTS):
        names += [topics.robot_goal(i), topics.robot_path(i), topics.robot_command(i)]
    known = {topics.absolute(n) for n in names}
    named = set(layout['configById']['3D!field']['topics'])
    for cfg in layout['configById'].values():
        for key in ('topicPath', 'topicName'):
            if key in cfg:
                named.add(cfg[key].split('.')[0])
        named |= {p['value'].split('.')[0] for p in cfg.get('paths', [])}
        if 'imageMode' in cfg:
            named.add(cfg['imageMode']['imageTopic'])
    assert named <= known, named - known
    assert {topics.absolute(topics.STOP), topics.absolute(topics.CAMERA_IMAGE)} <= named

    def panels(node) -> set[str]:
        return {node} if isinstance(node, str) else panels(node['first']) | panels(node['second'])
    assert panels(layout['layout']) == set(layout['configById'])


def test_status_and_grid_decoders_read_what_rclpy_writes():
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
    from nav_msgs.msg import OccupancyGrid
    from rclpy.serialization import serialize_message
    msg = DiagnosticArray()
    msg.header.stamp.sec, msg.header.frame_id = 7, 'field'
    msg.status = [DiagnosticStatus(level=DiagnosticStatus.WARN, name='planner/robot_1',
                                   message='no path', hardware_id='robot_1',
                                   values=[KeyValue(key='cells', value='0')]),
                  DiagnosticStatus(level=DiagnosticStatus.OK, name='x', message='')]
    stamp, frame, st = cdr.decode_diagnostic_array(serialize_message(msg))
    assert (stamp, frame) == ((7, 0), 'field')
    assert st == [cdr.StatusFields(1, 'planner/robot_1', 'no path', 'robot_1', [('cells', '0')]),
                  cdr.StatusFields(0, 'x', '', '', [])]
    g = OccupancyGrid()
    g.info.resolution, g.info.width, g.info.height = 0.045, 3, 2
    g.info.origin.position.x = -0.9
    g.data = [0, 5, 100, -1, 7, 60]
    _, _, info, cells = cdr.decode_occupancy_grid(serialize_message(g))
    assert (info.width, info.height, info.origin[0]) == (3, 2, -0.9)
    assert info.resolution == pytest.approx(0.045)
    assert cells.tolist() == [0, 5, 100, -1, 7, 60]
