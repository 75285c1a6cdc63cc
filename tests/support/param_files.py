"""The check every node package's config/<node>.yaml gets: it lists exactly the parameters
the node declares, each with its default and its type, it is a valid params file for the
node, and setup.py installs it."""
from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import yaml
from rosutil import ROOT

ROS_OWN = {'use_sim_time', 'start_type_description_service'}   # declared by rclpy itself


def declared(node: Any) -> dict:
    return {n: p.value for n, p in node.get_parameters_by_prefix('').items() if n not in ROS_OWN}


def typed(values: dict) -> dict:
    """Values with their types, lists element by element: 1 and 1.0 differ for ROS."""
    return {k: [(type(x), x) for x in v] if isinstance(v, list | tuple) else (type(v), v)
            for k, v in values.items()}


def check_config_file(package: str, name: str, make_node: Callable[..., Any]) -> None:
    pkg = ROOT / 'src' / package
    path: Path = pkg / 'config' / f'{name}.yaml'
    data = yaml.safe_load(path.read_text())
    assert list(data) == [name] and list(data[name]) == ['ros__parameters']
    node = make_node()
    try:
        assert node.get_name() == name
        assert typed(data[name]['ros__parameters']) == typed(declared(node))
    finally:
        node.destroy_node()
    make_node(cli_args=['--ros-args', '--params-file', str(path)]).destroy_node()
    assert f"'config/{name}.yaml'" in (pkg / 'setup.py').read_text()
