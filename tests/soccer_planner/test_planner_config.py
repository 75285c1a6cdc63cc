"""config/soccer_planner.yaml lists exactly the parameters the planner node declares, with their
defaults and types; it is a valid params file and it is installed."""
from __future__ import annotations

from functools import partial

from param_files import check_config_file

from soccer_msgs_py.topics import NodeName


def test_config_file_lists_every_declared_parameter_with_its_default(ros_context):
    from soccer_planner.node import PlannerNode
    check_config_file('soccer_planner', NodeName.PLANNER.value,
                      partial(PlannerNode, context=ros_context))
