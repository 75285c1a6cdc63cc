"""config/soccer_sim.yaml: every parameter the node declares, with its default, in ROS 2's
params-file format, installed to share/soccer_sim/config."""
from __future__ import annotations

from pathlib import Path

import pytest
import yaml
from rclpy.parameter import Parameter

from soccer_msgs_py import topics

PKG = Path(__file__).resolve().parents[2] / 'src' / 'soccer_sim'
CONFIG = PKG / 'config' / 'soccer_sim.yaml'
# rclpy's own, on every node.
BUILTIN = {'use_sim_time', 'start_type_description_service'}
# The test listens on any free port; the yaml's rf_port is checked against topics.RF_PORT.
ANY_PORT = [Parameter('rf_port', value=0)]


def declared(node) -> dict:
    return {n: node.get_parameter(n).value for n in node._parameters if n not in BUILTIN}


def the_yaml() -> dict:
    doc = yaml.safe_load(CONFIG.read_text())
    assert list(doc) == [topics.NodeName.SIM.value]
    return doc[topics.NodeName.SIM.value]['ros__parameters']


def test_the_yaml_lists_every_declared_parameter_with_its_default(ros_context):
    from soccer_sim.node import SimNode
    node = SimNode(context=ros_context, parameter_overrides=ANY_PORT)
    try:
        defaults = declared(node)
    finally:
        node.destroy_node()
    listed = the_yaml()
    assert sorted(listed) == sorted(defaults)
    assert listed.pop('rf_port') == topics.RF_PORT
    defaults.pop('rf_port')
    for name, value in defaults.items():
        assert listed[name] == value and type(listed[name]) is type(value), name


def test_the_node_reads_the_yaml_as_a_params_file(ros_context, tmp_path):
    """The file's key is the node's name: ROS applies it (a changed copy shows it)."""
    from soccer_sim.node import SimNode
    changed = CONFIG.read_text().replace('seed: 1 ', 'seed: 7 ').replace('noise: 2.0', 'noise: 0.5')
    path = tmp_path / 'sim.yaml'
    path.write_text(changed)
    node = SimNode(context=ros_context, parameter_overrides=ANY_PORT,
                   cli_args=['--ros-args', '--params-file', str(path)])
    try:
        got = declared(node)
    finally:
        node.destroy_node()
    assert (got['seed'], got['noise'], got['width']) == (7, 0.5, 320)


def test_setup_installs_the_yaml():
    assert "('share/' + package_name + '/config', ['config/soccer_sim.yaml'])" in (
        PKG / 'setup.py').read_text()


@pytest.mark.parametrize('line', [s for s in CONFIG.read_text().splitlines()
                                  if s.startswith('    ') and ':' in s])
def test_every_parameter_line_has_a_comment(line):
    assert '#' in line and line.split('#', 1)[1].strip(), line
