"""`soccer-match` itself: every node its own process, on the test's own DDS domain."""
from __future__ import annotations

import json
import math
import os
import re
import signal
import subprocess
import sys
from pathlib import Path

import pytest
from rosutil import node_env, spin_until

pytestmark = pytest.mark.timeout(600)
MATCH = str(Path(sys.executable).parent / 'soccer-match')


def _match(tmp_path, domain: int, *args: str) -> subprocess.Popen:
    cmd = [MATCH, '--domain', str(domain), '--no-progress', '--log-dir', str(tmp_path / 'logs'),
           '--summary', str(tmp_path / 'summary.json'), *args]
    return subprocess.Popen(cmd, env=node_env(domain), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


def _finish(p: subprocess.Popen, timeout: float = 300.0) -> tuple[int, str]:
    try:
        out, err = p.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        p.send_signal(signal.SIGINT)
        out, err = p.communicate(timeout=60)
        raise AssertionError(f'soccer-match did not end: {err[-2000:]}') from None
    return p.returncode, out + err


def _wait_for_strategy(ros_context, timeout: float = 120.0) -> None:
    """Spins a node of the test's own until the match's strategy has answered an image."""
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node

    from soccer_msgs_py import topics
    from soccer_msgs_py.qos import SENSOR_SUB
    node = Node('test_match_watcher', context=ros_context)
    got = []
    node.create_subscription(DiagnosticArray, topics.STRATEGY_STATUS, got.append, SENSOR_SUB)
    ex = SingleThreadedExecutor(context=ros_context)
    ex.add_node(node)
    try:
        assert spin_until(ex, lambda: len(got) >= 25, timeout), 'the stack never answered'
    finally:
        ex.shutdown()
        node.destroy_node()


def _children(pid: int) -> dict[str, int]:
    """The match's child processes: {console script: pid}, from /proc."""
    out = {}
    for d in Path('/proc').iterdir():
        if not d.name.isdigit():
            continue
        try:
            stat = (d / 'stat').read_text()
            ppid = int(stat.rsplit(')', 1)[1].split()[1])
            cmd = (d / 'cmdline').read_bytes().split(b'\0')
        except (OSError, ValueError, IndexError):
            continue
        if ppid == pid and cmd:
            # A console script runs as `python .venv/bin/soccer-x ...`.
            for arg in cmd[:2]:
                name = os.path.basename(arg.decode())
                if name.startswith('soccer-'):
                    out[name] = int(d.name)
    return out


def _read_bag(path: Path) -> dict[str, int]:
    from soccer_recording.bagfile import BagReader
    r = BagReader(path)
    counts: dict[str, int] = {}
    try:
        for m in r.messages():
            counts[m.topic] = counts.get(m.topic, 0) + 1
    finally:
        r.close()
    return counts


def test_match_plays_records_and_summarises(tmp_path, ros_domain):
    rec = tmp_path / 'rec'
    p = _match(tmp_path, ros_domain, '--duration', '8', '--opponent', 'idle', '--record', str(rec))
    rc, text = _finish(p)
    assert rc == 0, text[-3000:]
    s = json.loads((tmp_path / 'summary.json').read_text())
    assert s['end'] == 'duration reached'
    assert s['duration'] >= 8.0
    assert set(s['exit_codes'].values()) == {0}, s['exit_codes']
    f = s['frames']
    assert f['sim'] == 200                  # 25 Hz for 8 s of simulated time
    # The simulator held its time until vision, the monitor and the recorder read its image,
    # so the match's first seconds are not lost to discovery (they were: 50 of 125 images
    # answered in a 5 s match before the wait).
    assert s['clock_wait_s'] is not None and s['clock_wait_s'] >= 0
    assert f['monitor_images'] >= 0.9 * f['sim'] and f['vision'] >= 0.9 * f['sim']
    assert f['strategy'] >= 0.9 * f['sim']
    assert s['dropped']['vision'] <= 0.1 * f['vision']
    assert f['planner'] > 0 and f['rf_bridge'] > 0
    assert s['compute_latency']['samples'] > 0
    assert s['compute_latency']['p50_ms'] > 0
    assert s['record'] == str(rec.resolve())
    counts = _read_bag(rec)
    for topic in ('/camera/image_raw', '/camera/camera_info', '/vision/home_robots',
                  '/strategy/status', '/robot_0/command', '/clock', '/game/score'):
        assert counts.get(topic, 0) > 0, f'{topic} not recorded: {sorted(counts)}'
    assert f['recorder'] == sum(counts.values())
    assert counts['/camera/image_raw'] >= 0.9 * f['sim']     # the recorder's first images too
    assert 'score' in text and str(rec) in text  # the printed summary


def test_ctrl_c_stops_every_child_cleanly_and_completes_the_recording(tmp_path, ros_domain,
                                                                     ros_context):
    rec = tmp_path / 'rec'
    p = _match(tmp_path, ros_domain, '--duration', '600', '--record', str(rec))
    try:
        _wait_for_strategy(ros_context)
    except BaseException:
        p.send_signal(signal.SIGINT)
        _finish(p)
        raise
    p.send_signal(signal.SIGINT)
    rc, text = _finish(p)
    assert rc == 0, text[-3000:]
    s = json.loads((tmp_path / 'summary.json').read_text())
    assert s['end'] == 'interrupted'
    assert set(s['exit_codes']) == {'recorder', 'sim', 'vision', 'planner', 'strategy', 'rf_bridge'}
    assert set(s['exit_codes'].values()) == {0}, s['exit_codes']
    # Readable to its end (metadata written on the clean stop); the recorder subscribes to a
    # topic once it discovers it, so it may miss the first few messages.
    assert (rec / 'metadata.yaml').exists()
    assert _read_bag(rec).get('/strategy/status', 0) >= 10


def test_a_node_that_dies_is_restarted_robots_stop_meanwhile_then_the_limit_ends_it(
        tmp_path, ros_domain, ros_context):
    """--max-restarts 1: the strategy killed once is started again (one line; the robots stop
    until it answers, then play on); killed again, the match ends, named, non-zero."""
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import PoseArray
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node

    from soccer_msgs_py import topics
    from soccer_msgs_py.qos import SENSOR_SUB
    p = _match(tmp_path, ros_domain, '--duration', '600', '--opponent', 'idle',
               '--max-restarts', '1')
    node = Node('test_restart_watcher', context=ros_context)
    # ('truth', stamp, [(x, y) of home 0..2]) and ('status', stamp), in arrival order. By
    # stamp, not arrival: the reader's queue still holds statuses of the killed strategy.
    events: list = []

    def stamp(m) -> float:
        return m.header.stamp.sec + m.header.stamp.nanosec * 1e-9
    node.create_subscription(
        PoseArray, topics.SIM_GROUND_TRUTH,
        lambda m: events.append(('truth', stamp(m),
                                 [(q.position.x, q.position.y) for q in m.poses[1:4]])),
        SENSOR_SUB)
    node.create_subscription(DiagnosticArray, topics.STRATEGY_STATUS,
                             lambda m: events.append(('status', stamp(m))), SENSOR_SUB)
    ex = SingleThreadedExecutor(context=ros_context)
    ex.add_node(node)

    def statuses(after: float) -> list[float]:
        return [e[1] for e in events if e[0] == 'status' and e[1] > after]

    def moved(after: float) -> float:
        """The largest distance a home robot went between truths stamped after `after`."""
        truths = [e[2] for e in events if e[0] == 'truth' and e[1] > after]
        if len(truths) < 2:
            return 0.0
        return max(math.dist(a, b) for a, b in zip(truths[0], truths[-1]))

    def latest() -> float:
        return max((e[1] for e in events), default=0.0)

    try:
        assert spin_until(ex, lambda: len(statuses(0.0)) >= 25 and moved(0.0) > 0.05, 120), \
            'no play'
        first = _children(p.pid)['soccer-strategy']
        os.kill(first, signal.SIGKILL)
        assert spin_until(ex, lambda: _children(p.pid).get('soccer-strategy', first) != first,
                          60), 'the strategy was not restarted'
        second = _children(p.pid)['soccer-strategy']
        # Sim time a little past the kill: later statuses are the new strategy's (it takes
        # seconds to start), the queued ones of the first are older.
        killed = latest() + 0.3
        assert spin_until(ex, lambda: statuses(killed), 120), 'the new strategy is silent'
        back = min(statuses(killed))
        # Between the kill and the image the new strategy answered first, every robot came to
        # rest: five images in a row in which no home robot moved 1 mm.
        truths = sorted((e[1], e[2]) for e in events
                        if e[0] == 'truth' and killed - 0.3 <= e[1] <= back)
        steps = [max(math.dist(a, b) for a, b in zip(t0[1], t1[1]))
                 for t0, t1 in zip(truths, truths[1:])]
        assert any(all(d < 0.001 for d in steps[k:k + 5]) for k in range(len(steps) - 4)), \
            ('robots never stopped while the strategy was down', len(truths),
             [round(d * 1000, 1) for d in steps])
        assert spin_until(ex, lambda: moved(back) > 0.05, 120), 'robots did not play again'
        os.kill(second, signal.SIGKILL)
    except BaseException:
        p.send_signal(signal.SIGINT)
        _finish(p)
        raise
    finally:
        ex.shutdown()
        node.destroy_node()
    rc, text = _finish(p)
    assert rc == 1, text[-3000:]
    assert len(re.findall(r'strategy died \(killed by SIGKILL\) at [0-9.]+ s; restarted '
                          r'\(1 of 1\)', text)) == 1, text[-3000:]
    assert ('ending the match: strategy died (killed by SIGKILL) after 1 restarts '
            '(--max-restarts 1)') in text
    s = json.loads((tmp_path / 'summary.json').read_text())
    assert s['failed'] == 'strategy' and s['restarts'] == {'strategy': 1}
    assert 'restarts   strategy 1' in text
    others = {k: v for k, v in s['exit_codes'].items() if k != 'strategy'}
    assert set(others.values()) == {0}, others


def test_a_dead_simulator_is_not_restarted_and_ends_the_match(tmp_path, ros_domain,
                                                              ros_context):
    p = _match(tmp_path, ros_domain, '--duration', '600')
    try:
        _wait_for_strategy(ros_context)
        kids = _children(p.pid)
        assert 'soccer-sim' in kids, kids
        os.kill(kids['soccer-sim'], signal.SIGKILL)
    except BaseException:
        p.send_signal(signal.SIGINT)
        _finish(p)
        raise
    rc, text = _finish(p)
    assert rc == 1
    assert 'sim died (killed by SIGKILL)' in text and 'restarted' not in text
    s = json.loads((tmp_path / 'summary.json').read_text())
    assert s['failed'] == 'sim' and s['restarts'] == {}
    others = {k: v for k, v in s['exit_codes'].items() if k != 'sim'}
    assert set(others.values()) == {0}, others


def test_a_node_that_cannot_start_is_named(tmp_path, ros_domain):
    params = tmp_path / 'vision.yaml'
    params.write_text('soccer_vision:\n  ros__parameters:\n    mode: no_such_mode\n')
    p = _match(tmp_path, ros_domain, '--duration', '10', '--params', f'soccer_vision={params}')
    rc, text = _finish(p)
    assert rc == 1
    assert 'vision died' in text


def test_a_parameter_no_node_declares_ends_the_match_in_one_line(tmp_path, ros_domain):
    params = tmp_path / 'vision.yaml'
    params.write_text('soccer_vision:\n  ros__parameters:\n    moed: chroma\n')
    p = _match(tmp_path, ros_domain, '--duration', '30', '--params', f'soccer_vision={params}')
    rc, text = _finish(p)
    assert rc == 2
    lines = [ln for ln in text.splitlines() if 'has no parameter' in ln]
    assert lines == [f'soccer-match: --params soccer_vision={params}: soccer_vision has no '
                     'parameter moed'], text
    assert 'Traceback' not in text


def test_params_for_an_unknown_node_are_refused_in_one_line(tmp_path, ros_domain):
    params = tmp_path / 'p.yaml'
    params.write_text('vision:\n  ros__parameters:\n    mode: chroma\n')
    for name in ('bogus', 'vision'):   # 'vision' is a summary label, not a node name
        p = _match(tmp_path, ros_domain, '--params', f'{name}={params}')
        rc, text = _finish(p, 60)
        assert rc == 2
        assert text.strip().splitlines() == [
            f"soccer-match: --params {name}={params}: no node {name!r} in this match; the "
            'nodes are soccer_vision, soccer_planner, soccer_strategy, soccer_rf_bridge, '
            'soccer_sim']


def test_bad_options_are_refused(tmp_path, ros_domain):
    for bad in (['--resolution', '320'], ['--opponent', 'bots'], ['--duration', '-1']):
        p = _match(tmp_path, ros_domain, *bad)
        rc, text = _finish(p, 60)
        assert rc == 2 and 'soccer-match' in text
