"""node_runner: --help without starting the node; one line only for the node's own start-up
errors, a traceback for a programming error (issue 17)."""
from __future__ import annotations

import socket
import subprocess
import sys

import pytest
from rosutil import BIN, node_env

from soccer_msgs_py import topics


def run(cmd: list[str], domain: int, timeout: float = 60.0) -> subprocess.CompletedProcess:
    return subprocess.run(cmd, env=node_env(domain), capture_output=True, text=True,
                          timeout=timeout)


def test_help_on_the_simulator_lists_its_parameters_and_does_not_bind_its_port(ros_domain):
    with socket.socket() as held:
        held.bind((topics.RF_HOST, 0))
        held.listen()
        port = held.getsockname()[1]
        # Were the node started, it could not listen on the held port: exit 2.
        p = run([str(BIN / 'soccer-sim'), '--help', '--ros-args', '-p', f'rf_port:={port}'],
                ros_domain)
    assert p.returncode == 0, p.stderr
    assert 'simulating' not in p.stdout + p.stderr
    for name in ('rf_port', 'opponent', 'camera_rate', 'free_ball_after'):
        assert f'  {name} ' in p.stdout, p.stdout
    assert 'TCP port of the RF receiver' in p.stdout   # the description, with the default
    assert '7424' in p.stdout


@pytest.mark.parametrize('script, names', [
    ('soccer-planner', ('columns', 'potential_robot', 'max_future')),
    ('soccer-strategy', ('keeper_id', 'max_age', 'max_future')),
    ('soccer-vision', ('window_m', 'area_lo', 'min_blob_area')),
    ('soccer-rf-bridge', ('port', 'max_gap', 'robot_ids'))])
def test_help_on_a_node_prints_its_parameters_and_exits_0(ros_domain, script, names):
    p = run([str(BIN / script), '--help'], ros_domain)
    assert p.returncode == 0, p.stderr
    assert p.stdout.startswith(f'usage: {script}')
    for name in names:
        line = next((ln for ln in p.stdout.splitlines() if ln.startswith(f'  {name} ')), '')
        assert len(line.split()) >= 3, (name, p.stdout)   # name, default, description
    assert 'use_sim_time' not in p.stdout   # rclpy's own are not the node's


_SCRIPT = '''
import sys
from rclpy.node import Node
from soccer_msgs_py.node_runner import StartupError, run_node

class Broken(Node):
    def __init__(self):
        super().__init__('broken')
        if sys.argv[1] == 'startup':
            raise StartupError('parameter x must be positive, got -1')
        {}['missing']   # a programming error

sys.exit(run_node(Broken, argv=sys.argv[:1], prog='broken'))
'''


def test_a_start_up_error_is_one_line(ros_domain):
    p = run([sys.executable, '-c', _SCRIPT, 'startup'], ros_domain)
    lines = [ln for ln in p.stderr.splitlines() if ln.strip()]
    assert p.returncode == 2 and lines == ['broken: cannot start: parameter x must be positive, '
                                           'got -1'], p.stderr


def test_a_programming_error_keeps_its_traceback(ros_domain):
    p = run([sys.executable, '-c', _SCRIPT, 'bug'], ros_domain)
    assert p.returncode != 0
    assert 'Traceback' in p.stderr and "KeyError: 'missing'" in p.stderr, p.stderr
