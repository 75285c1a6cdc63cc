"""Topic names of INTERFACES.md; per-robot topics are built by the functions below."""
from __future__ import annotations

CAMERA_IMAGE = '/camera/image_raw'
CAMERA_INFO = '/camera/camera_info'
CAMERA_POSE = '/camera/pose'

VISION_HOME = '/vision/home_robots'
VISION_OPPONENTS = '/vision/opponents'
VISION_BALL = '/vision/ball'
VISION_STATUS = '/vision/status'
VISION_DEBUG_IMAGE = '/vision/debug_image'

PLANNER_POTENTIAL = '/planner/potential'
STRATEGY_STATUS = '/strategy/status'
RF_STATUS = '/rf/status'
STOP = '/soccer/stop'

CLOCK = '/clock'
SIM_GROUND_TRUTH = '/sim/ground_truth'
GAME_SCORE = '/game/score'

FIELD_FRAME = 'field'
CAMERA_FRAME = 'camera_optical'


def robot_goal(n: int) -> str:
    return f'/robot_{n}/goal'


def robot_path(n: int) -> str:
    return f'/robot_{n}/path'


def robot_command(n: int) -> str:
    return f'/robot_{n}/command'
