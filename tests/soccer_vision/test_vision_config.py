"""config/soccer_vision.yaml and config/soccer_camera_capture.yaml, installed with the package,
list exactly the parameters each node declares, each with its default and its type, and each
node takes its file as a params file."""
from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from soccer_msgs_py.topics import NodeName

PKG = Path(__file__).resolve().parents[2] / 'src' / 'soccer_vision'
ROS_OWN = {'use_sim_time', 'start_type_description_service'}   # declared by rclpy itself


def declared(node) -> dict:
    return {n: p.value for n, p in node.get_parameters_by_prefix('').items() if n not in ROS_OWN}


def typed(values: dict) -> dict:
    """Values with their types, lists element by element: 1 and 1.0 differ for ROS."""
    return {k: [(type(x), x) for x in v] if isinstance(v, list | tuple) else (type(v), v)
            for k, v in values.items()}


class _NoCamera:
    """Stands in for cv2.VideoCapture: this test is about parameters, not frames."""
    def read(self):
        return False, None

    def set(self, *_):
        return True

    def release(self):
        pass


def _vision_node(**kw):
    from soccer_vision.node import VisionNode
    return VisionNode(**kw)


def _capture_node(**kw):
    from soccer_vision import capture
    return capture.CaptureNode(**kw)


@pytest.mark.parametrize('name,make', [(NodeName.VISION.value, _vision_node),
                                       (NodeName.CAMERA_CAPTURE.value, _capture_node)])
def test_config_file_lists_every_declared_parameter_with_its_default(ros_context, monkeypatch,
                                                                     name, make):
    from soccer_vision import capture
    monkeypatch.setattr(capture, 'open_capture', lambda *a: _NoCamera())
    path = PKG / 'config' / f'{name}.yaml'
    data = yaml.safe_load(path.read_text())
    assert list(data) == [name] and list(data[name]) == ['ros__parameters']
    node = make(context=ros_context)
    try:
        assert node.get_name() == name
        assert typed(data[name]['ros__parameters']) == typed(declared(node))
    finally:
        node.destroy_node()
    # the file is a valid --params-file for this node, and it is installed
    make(context=ros_context, cli_args=['--ros-args', '--params-file', str(path)]).destroy_node()
    assert f"'config/{name}.yaml'" in (PKG / 'setup.py').read_text()
