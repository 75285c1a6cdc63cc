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
PLANNER_STATUS = '/planner/status'
STRATEGY_STATUS = '/strategy/status'
RF_STATUS = '/rf/status'
RECORD_STATUS = '/record/status'
STOP = '/soccer/stop'

CLOCK = '/clock'
SIM_GROUND_TRUTH = '/sim/ground_truth'
GAME_SCORE = '/game/score'
# The simulator's controls (a console's buttons): pause (Bool, latched), kick-off (Empty),
# put the ball somewhere (PointStamped in field).
SIM_PAUSE = '/sim/pause'
SIM_RESET = '/sim/reset'
SIM_PLACE_BALL = '/sim/place_ball'

FIELD_FRAME = 'field'
CAMERA_FRAME = 'camera_optical'


def robot_goal(n: int) -> str:
    return f'/robot_{n}/goal'


def robot_path(n: int) -> str:
    return f'/robot_{n}/path'


def robot_command(n: int) -> str:
    return f'/robot_{n}/command'
