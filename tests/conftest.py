"""Test isolation for ROS: every test gets its own DDS domain; the project's DDS profile."""
from __future__ import annotations

import itertools
import os

import pytest

from soccer_msgs_py.dds import use_project_profile

use_project_profile()
os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')

# Domains 1..200 (above 232 fails); start from the pid so two pytest runs rarely meet.
_domains = itertools.count(1 + os.getpid() % 150)


def next_domain() -> int:
    return 1 + (next(_domains) - 1) % 200


@pytest.fixture
def ros_domain() -> int:
    """A DDS domain id of this test alone (for rclpy.init and for child processes)."""
    return next_domain()


@pytest.fixture
def ros_context(ros_domain):
    """An initialised rclpy context on the test's own domain."""
    import rclpy
    from rclpy.context import Context
    ctx = Context()
    rclpy.init(context=ctx, domain_id=ros_domain)
    yield ctx
    rclpy.try_shutdown(context=ctx)
