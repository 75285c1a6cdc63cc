"""Every name the stack spells: topics (INTERFACES.md), node names, default ports, robot ids.

Per-robot topics are built by the functions below. Nothing else in the project writes these
strings or numbers.

Topic names are relative (INTERFACES.md, Two teams): a node in the root namespace has them as
INTERFACES.md spells them ('vision/ball' is /vision/ball), and a second stack started with
`--ros-args -r __ns:=/yellow` has its own (/yellow/vision/ball), remapping only what the teams
share to the root names (soccer_bringup.teams.SHARED_TOPICS). /clock stays absolute: rclpy's
TimeSource reads /clock in any namespace. `absolute()` gives a name as recordings and ROS tools
show it.
"""
from __future__ import annotations

from enum import StrEnum

from .geometry import NUM_HOME_ROBOTS


class NodeName(StrEnum):
    """Node names: also the keys of parameter files and of `soccer-match --params NAME=FILE`."""
    SIM = 'soccer_sim'
    VISION = 'soccer_vision'
    PLANNER = 'soccer_planner'
    STRATEGY = 'soccer_strategy'
    RF_BRIDGE = 'soccer_rf_bridge'
    RECORD = 'soccer_record'
    REPLAY = 'soccer_replay'
    CAMERA_CAPTURE = 'soccer_camera_capture'
    MATCH_MONITOR = 'soccer_match_monitor'
    CONSOLE = 'soccer_console'


ROBOT_IDS: tuple[int, ...] = tuple(range(NUM_HOME_ROBOTS))

RF_HOST = '127.0.0.1'      # where the simulator's radio receivers listen
RF_PORT = 7424             # the blue (home) team's radio (INTERFACES.md, RF link)
RF_PORT_OPPONENT = 7425    # the yellow team's radio (INTERFACES.md, Two teams)
CONSOLE_HOST = '127.0.0.1'  # where soccer-console serves its page
CONSOLE_PORT = 8080

CAMERA_IMAGE = 'camera/image_raw'
CAMERA_INFO = 'camera/camera_info'
CAMERA_POSE = 'camera/pose'

VISION_HOME = 'vision/home_robots'
VISION_OPPONENTS = 'vision/opponents'
VISION_BALL = 'vision/ball'
VISION_STATUS = 'vision/status'
VISION_DEBUG_IMAGE = 'vision/debug_image'

PLANNER_POTENTIAL = 'planner/potential'
PLANNER_STATUS = 'planner/status'
STRATEGY_STATUS = 'strategy/status'
RF_STATUS = 'rf/status'
RECORD_STATUS = 'record/status'
STOP = 'soccer/stop'

CLOCK = '/clock'   # absolute (see above)
SIM_GROUND_TRUTH = 'sim/ground_truth'
GAME_SCORE = 'game/score'
# The simulator's controls (a console's buttons): pause (Bool, latched), kick-off (Empty),
# put the ball somewhere (PointStamped in field).
SIM_PAUSE = 'sim/pause'
SIM_RESET = 'sim/reset'
SIM_PLACE_BALL = 'sim/place_ball'

FIELD_FRAME = 'field'
CAMERA_FRAME = 'camera_optical'


def robot_goal(n: int) -> str:
    return f'robot_{n}/goal'


def robot_path(n: int) -> str:
    return f'robot_{n}/path'


def robot_command(n: int) -> str:
    return f'robot_{n}/command'


def absolute(name: str, namespace: str = '/') -> str:
    """A topic's fully qualified name in a namespace (an absolute name stays as it is)."""
    if name.startswith('/'):
        return name
    return f"{namespace.rstrip('/')}/{name}"
