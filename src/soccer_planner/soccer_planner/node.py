"""Placeholder until issue 3 builds it."""
import sys

from soccer_msgs_py.node_runner import not_built


def main() -> None:
    sys.exit(not_built('soccer-planner', 3))
