"""config/soccer_rf_bridge.yaml lists exactly the parameters the RF bridge node declares, with their
defaults and types; it is a valid params file and it is installed."""
from __future__ import annotations

from functools import partial

from param_files import check_config_file

from soccer_msgs_py.topics import NodeName


def test_config_file_lists_every_declared_parameter_with_its_default(ros_context):
    from soccer_rf_bridge.node import RfBridgeNode
    check_config_file('soccer_rf_bridge', NodeName.RF_BRIDGE.value,
                      partial(RfBridgeNode, context=ros_context))
