"""Makes every node use the project's Fast DDS profile unless the user chose another."""
from __future__ import annotations

import os
from importlib import resources

PROFILE_VARS = ('FASTRTPS_DEFAULT_PROFILES_FILE', 'FASTDDS_DEFAULT_PROFILES_FILE')


def profile_path() -> str:
    return str(resources.files(__package__).joinpath('data/fastdds_profile.xml'))


def use_project_profile(env: dict | None = None) -> dict:
    """Sets the profile variables in env (default os.environ) where unset; returns env.

    Must run before the first rclpy.init of the process: Fast DDS reads it when it starts.
    """
    env = os.environ if env is None else env
    if not any(env.get(v) for v in PROFILE_VARS):
        env['FASTRTPS_DEFAULT_PROFILES_FILE'] = profile_path()
    env.setdefault('RMW_IMPLEMENTATION', 'rmw_fastrtps_cpp')
    return env
