"""The match's process supervisor and bookkeeping, with real child processes.

No ROS here: children are small Python programs that behave like nodes do (or misbehave).
"""
from __future__ import annotations

import json
import struct
import sys
import time

import numpy as np
import pytest

from soccer_bringup.config import (
    MatchConfig,
    child_specs,
    free_domain,
    node_parameters,
    params_file_names,
    parse_resolution,
    ros_value,
    undeclared_parameters,
)
from soccer_bringup.stats import GoalLog, StampMatcher, dropped
from soccer_bringup.supervisor import ChildSpec, Supervisor
from soccer_msgs_py.stats import percentile
from soccer_msgs_py.topics import NodeName

PY = sys.executable

# A child that writes when it got which signal and how it ended, to a file given as argv[1].
CHILD = r'''
import signal, sys, time
out, mode = sys.argv[1], sys.argv[2]
def log(text):
    with open(out, 'a') as f:
        f.write(f'{time.monotonic():.6f} {text}\n')
def on(sig, _):
    log(f'got {signal.Signals(sig).name}')
    if mode == 'clean' or (mode == 'term' and sig == signal.SIGTERM):
        log('exit 0'); sys.exit(0)
signal.signal(signal.SIGINT, on)
signal.signal(signal.SIGTERM, on)
log('up')
while True:
    time.sleep(0.01)
'''


def _spec(name: str, tmp_path, mode: str) -> ChildSpec:
    return ChildSpec(name, [PY, '-c', CHILD, str(tmp_path / f'{name}.events'), mode])


def _wait_up(tmp_path, names, timeout=30.0) -> None:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if all((tmp_path / f'{n}.events').exists() for n in names):
            return
        time.sleep(0.02)
    raise AssertionError('children did not start')


def test_a_child_that_dies_is_found_with_its_reason_and_output(tmp_path):
    sup = Supervisor(tmp_path / 'logs', {})
    ok = sup.start(_spec('ok', tmp_path, 'clean'))
    bad = sup.start(ChildSpec('vision', [
        PY, '-c', 'import sys; print("vision: cannot start: no camera"); sys.exit(3)']))
    end = time.monotonic() + 30
    while sup.dead() is None and time.monotonic() < end:
        time.sleep(0.02)
    dead = sup.dead()
    assert dead is bad
    _wait_up(tmp_path, ['ok'])  # a child stopped before it set its handlers dies of SIGINT
    assert dead.why() == 'exit status 3'
    assert 'no camera' in dead.tail()
    assert ok.alive()
    sup.stop_all()
    assert ok.popen.returncode == 0


def test_a_dead_child_restarted_keeps_its_place_its_log_and_counts(tmp_path):
    sup = Supervisor(tmp_path / 'logs', {})
    first = sup.start(_spec('first', tmp_path, 'clean'))
    bad = sup.start(ChildSpec('planner', [PY, '-c', 'print("run"); raise SystemExit(4)']))
    last = sup.start(_spec('last', tmp_path, 'clean'))
    end = time.monotonic() + 30
    while sup.dead() is None and time.monotonic() < end:
        time.sleep(0.02)
    assert sup.dead() is bad and bad.why() == 'exit status 4'
    again = sup.restart(bad)
    assert again is not bad and again.restarts == 1 and again.spec is bad.spec
    assert [c.name for c in sup.children] == ['first', 'planner', 'last']  # same stop order
    end = time.monotonic() + 30
    while again.alive() and time.monotonic() < end:
        time.sleep(0.02)
    assert sup.dead() is again and sup.restart(again).restarts == 2
    _wait_up(tmp_path, ['first', 'last'])
    sup.stop_all()
    # Both runs' output in the one log, with the restart marked between them.
    log = (tmp_path / 'logs' / 'planner.log').read_text().splitlines()
    assert log[:3] == ['run', '--- planner exit status 4; restarted ---', 'run']
    assert first.popen.returncode == 0 and last.popen.returncode == 0


def test_stop_escalates_sigint_sigterm_sigkill_and_the_recorder_goes_last(tmp_path):
    sup = Supervisor(tmp_path / 'logs', {})
    names = {'clean': 'clean', 'term': 'term', 'stubborn': 'none', 'recorder': 'clean'}
    children = {n: sup.start(_spec(n, tmp_path, mode)) for n, mode in names.items()}
    _wait_up(tmp_path, names)
    sup.stop_all(last=('recorder',), timeouts=(3.0, 3.0, 3.0))
    assert children['clean'].popen.returncode == 0
    assert children['term'].popen.returncode == 0
    assert children['stubborn'].popen.returncode == -9
    ev = {n: (tmp_path / f'{n}.events').read_text().split('\n') for n in names}
    assert any('got SIGINT' in e for e in ev['term'])
    assert any('got SIGTERM' in e for e in ev['term'])
    assert any('got SIGTERM' in e for e in ev['stubborn'])

    def t(name, what):
        return min(float(line.split()[0]) for line in ev[name] if what in line)
    # The recorder heard nothing until every other child had ended.
    assert t('recorder', 'got SIGINT') > max(t('clean', 'exit 0'), t('term', 'exit 0'))


def test_cpu_seconds_of_a_busy_child(tmp_path):
    sup = Supervisor(tmp_path / 'logs', {})
    c = sup.start(ChildSpec('busy', [PY, '-c', 'import time\nt=time.process_time()\n'
                                     'while time.process_time()-t < 0.5: pass\ntime.sleep(60)']))
    end = time.monotonic() + 60
    while (c.cpu_seconds() or 0) < 0.4 and time.monotonic() < end:
        time.sleep(0.05)
    assert 0.4 <= c.cpu_seconds() < 5.0
    sup.stop_all()


def test_percentile_matches_numpy():
    rng = np.random.default_rng(3)
    for n in (1, 2, 7, 100):
        v = rng.exponential(size=n).tolist()
        for q in (0, 50, 95, 100):
            assert percentile(v, q) == pytest.approx(np.percentile(v, q))
    assert percentile([], 50) is None


def test_stamp_matcher_pairs_answers_with_their_image():
    m = StampMatcher()
    m.source(40, 1.00)
    m.source(80, 1.04)
    assert m.answer(80, 1.05) == pytest.approx(0.01)
    assert m.answer(40, 1.10) == pytest.approx(0.10)
    assert m.answer(40, 1.20) is None          # second answer of one image: not counted
    assert m.answer(999, 1.3) is None          # an image never seen
    assert m.answers == 3 and len(m.latencies) == 2


def test_dropped_counts_only_frames_between_the_first_and_last_answer():
    assert dropped([1, 2, 3, 4, 5], [1, 3]) == 1       # 2 lost; 4 and 5 in flight
    assert dropped([1, 2, 3, 4, 5, 6], [3, 5]) == 1    # 1, 2 before the node was up
    assert dropped([1, 2, 3], []) == 0
    assert dropped(range(10), range(10)) == 0


def test_goal_log_from_score_messages():
    g = GoalLog()
    g.update(0, 0, 1.0)
    g.update(1, 0, 12.5)
    g.update(1, 0, 13.0)
    g.update(1, 2, 40.0)
    assert g.score == (1, 2)
    assert g.goals == [{'team': 'home', 'time': 12.5}, {'team': 'opponent', 'time': 40.0},
                       {'team': 'opponent', 'time': 40.0}]


def test_cdr_header_stamp_of_a_real_serialized_image():
    from rclpy.serialization import serialize_message

    from soccer_msgs_py.convert import image_to_msg, sec_to_stamp
    from soccer_msgs_py.wire import cdr
    msg = image_to_msg(np.zeros((24, 32, 3), np.uint8), sec_to_stamp(12.34))
    assert cdr.header_stamp_ns(serialize_message(msg)) == 12_340_000_000
    assert struct.calcsize('<iI') == 8


def test_match_command_lines_carry_the_options():
    cfg = MatchConfig(seed=7, opponent='idle', width=640, height=480, record='/tmp/x')
    specs = {s.name: s.argv for s in child_specs(cfg, 7500)}
    # The camera source last: it starts the match once the others listen.
    assert list(specs) == ['recorder', 'vision', 'planner', 'strategy', 'rf_bridge', 'sim']
    assert specs['recorder'][1:3] == ['-o', '/tmp/x']
    sim = ' '.join(specs['sim'])
    for p in ('seed:=7', 'opponent:=idle', 'width:=640', 'height:=480', 'rf_port:=7500',
              '-r __node:=soccer_sim'):
        assert p in sim
    assert 'port:=socket://127.0.0.1:7500' in ' '.join(specs['rf_bridge'])
    for n in ('vision', 'planner', 'strategy', 'rf_bridge'):
        assert 'use_sim_time:=true' in specs[n]
    # Parameter dicts and --params files are keyed by the node names.
    cfg = MatchConfig(params_files={'soccer_planner': '/tmp/p.yaml'})
    planner = next(s.argv for s in child_specs(cfg, 7500) if s.name == 'planner')
    assert planner[planner.index('--params-file') + 1] == '/tmp/p.yaml'
    assert '__node:=soccer_planner' in planner
    hw = node_parameters(MatchConfig(hardware=True, serial_port='/dev/ttyUSB3'), 7424)
    assert set(hw) == {NodeName.VISION, NodeName.PLANNER, NodeName.STRATEGY,
                       NodeName.RF_BRIDGE, NodeName.CAMERA_CAPTURE}
    assert hw['soccer_rf_bridge']['port'] == '/dev/ttyUSB3'
    assert hw[NodeName.VISION]['use_sim_time'] is False
    assert ros_value([1.0, 0.5]) == '[1.0,0.5]' and ros_value(True) == 'true'
    assert parse_resolution('640x480') == (640, 480)
    with pytest.raises(ValueError):
        parse_resolution('640')


def test_free_domain_is_not_one_in_use():
    import socket
    d = free_domain()
    # Occupy its first participant's port: it is in use then.
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(('', 7400 + 250 * d + 10))
    try:
        from soccer_bringup.config import domain_in_use
        assert domain_in_use(d)
    finally:
        s.close()


def test_parameters_a_node_does_not_declare_are_found():
    names = params_file_names('soccer_vision:\n  ros__parameters:\n    mode: chroma\n'
                              '    moed: thesis\n    red: {radius: 3}\n'
                              '/**:\n  ros__parameters:\n    use_sim_time: true\n    x: 1\n'
                              'soccer_planner:\n  ros__parameters:\n    rows: 30\n')
    assert names == {'soccer_vision': {'mode', 'moed', 'red.radius'},
                     '/**': {'use_sim_time', 'x'}, 'soccer_planner': {'rows'}}
    declared = {'mode', 'red.radius', 'use_sim_time'}
    assert undeclared_parameters('soccer_vision', names, declared) == ['moed', 'x']
    assert undeclared_parameters('soccer_strategy', names, declared) == ['x']
    for bad in ('[1, 2]', 'soccer_vision: {mode: chroma}', 'a: [b'):
        with pytest.raises(ValueError):
            params_file_names(bad)


def test_summary_text_names_every_figure():
    from soccer_bringup.summary import format_summary
    s = {'score': [2, 1], 'goals': [{'team': 'home', 'time': 3.0}], 'duration': 60.0,
         'wall_time': 61.0, 'real_time_factor': 0.98, 'frames': {'sim': 1500},
         'dropped': {'vision': 0}, 'compute_latency': {'p50_ms': 4.0, 'p95_ms': 7.5, 'samples': 9},
         'record': '/tmp/r', 'end': 'duration reached'}
    text = format_summary(s)
    for part in ('2:1', 'home 3.0s', 'sim 1500', 'p95 7.5 ms', '/tmp/r'):
        assert part in text
    json.dumps(s)
