"""config/soccer_rf_bridge.yaml, installed with the package, lists exactly the parameters the
RF bridge node declares, each with its default and its type, and the node takes it as a params
file."""
from __future__ import annotations

from pathlib import Path

import yaml

from soccer_msgs_py.topics import NodeName

PKG = Path(__file__).resolve().parents[2] / 'src' / 'soccer_rf_bridge'
NAME = NodeName.RF_BRIDGE.value
ROS_OWN = {'use_sim_time', 'start_type_description_service'}   # declared by rclpy itself


def declared(node) -> dict:
    return {n: p.value for n, p in node.get_parameters_by_prefix('').items() if n not in ROS_OWN}


def typed(values: dict) -> dict:
    """Values with their types, lists element by element: 1 and 1.0 differ for ROS."""
    return {k: [(type(x), x) for x in v] if isinstance(v, list | tuple) else (type(v), v)
            for k, v in values.items()}


def test_config_file_lists_every_declared_parameter_with_its_default(ros_context):
    from soccer_rf_bridge.node import RfBridgeNode
    path = PKG / 'config' / f'{NAME}.yaml'
    data = yaml.safe_load(path.read_text())
    assert list(data) == [NAME] and list(data[NAME]) == ['ros__parameters']
    node = RfBridgeNode(context=ros_context)
    try:
        assert node.get_name() == NAME
        assert typed(data[NAME]['ros__parameters']) == typed(declared(node))
    finally:
        node.destroy_node()
    # the file is a valid --params-file for this node, and it is installed
    node = RfBridgeNode(context=ros_context, cli_args=['--ros-args', '--params-file', str(path)])
    node.destroy_node()
    assert f"'config/{NAME}.yaml'" in (PKG / 'setup.py').read_text()
