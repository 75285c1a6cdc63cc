"""Every timing and threshold of the strategy, with the thesis section it comes from.

Where the thesis gives a number it is quoted; where it gives none (or only a figure that is
missing from the text) the value is ours, marked "ours", and tuned in self-play
(`soccer-selfplay`). Distances the thesis gives in pixels are converted with its own scale:
320 px span the 40 grid columns (thesis 4.2: 8 px cells), so 1 px = FIELD.length / 320.
"""
from __future__ import annotations

import math

from soccer_msgs_py.geometry import BALL, COVER, FIELD

# Thesis 4.2: the 320 px image width holds the 40 cells of 8 px across the field's length.
METRES_PER_PIXEL = FIELD.length / 320.0


def px(pixels: float) -> float:
    """A thesis distance in pixels, in metres."""
    return pixels * METRES_PER_PIXEL


# --- behaviour locks (thesis 5.2.1): a behaviour cannot be switched off before these ---------
SHOOT_TIME = 0.500            # 5.2.1.2 Shoot, 500 ms
GOTO_TIME = 0.100             # 5.2.1.3 Go to Destination, 100 ms
DO_ANGLE_TIME = 0.700         # 5.2.1.4 Do Angle, 700 ms
TURN_TIME = 0.500             # 5.2.1.5 Turn, 500 ms
FORWARD_TURN_TIME = 0.700     # 5.2.1.6 Forward Turn, 700 ms
OPPONENT_TURN_TIME = 0.500    # 5.2.1.7 Opponent Turn, 500 ms
FORWARD_OPP_TURN_TIME = 0.500  # 5.2.1.8 Forward Opponent Turn, 500 ms
STOP_TIME = 0.0               # 5.2.1.9 Stop: no lock given; it is re-chosen every image
KEEPER_PATH_TIME = 0.0        # 5.2.1.10 Keeper Path: no lock given

# --- behaviour parameters -------------------------------------------------------------------
SHOOT_WAY, SHOOT_POWER = 8, 10      # 5.2.1.2: forward at maximum power
TURN_POWER = 10                     # 5.2.1.5: "with full speed"
FORWARD_TURN_POWER = 1              # 5.2.1.6: 7/9 at power 1, a circle about a robot wide
KEEPER_NEAR = px(16)                # 5.2.1.10: h under 16 px -> power 3, else 6
KEEPER_SLOW_POWER = 3               # 5.2.1.10
KEEPER_FAST_POWER = 6               # 5.2.1.10
KEEPER_DEADBAND = 0.012             # ours: closer than this the keeper Stops (5.2.2.4)
# Ours: Keeper Path steers back onto the keeper's line on the way (see keeper_path_command).
KEEPER_STEER = True
KEEPER_STEER_AHEAD = 0.08           # m along the line to the point it steers at
KEEPER_TURN_ANGLE = math.radians(55)  # beyond this off the line it turns on the spot
KEEPER_HOLD_X = 0.12                # m off its line (either way) it still slides along it
# Ours: the near post. A ball within NEAR_POST_X of the keeper's line (or behind it) and more
# than KEEPER_POST_Y off the goal's axis: the keeper stands at (goal line + KEEPER_POST_DEPTH,
# +-KEEPER_POST_Y), its body closing the gap to the post corner (less than a ball is wide).
KEEPER_NEAR_POST = True
NEAR_POST_X = 0.12
KEEPER_POST_Y = 0.175
# Ours: a ball at our end wall (within KEEPER_PRESS_X of the keeper's line) touching the keeper
# on its post side is pressed: Keeper Path at full power to a point on the line beyond the
# ball (at most KEEPER_PRESS_Y_MAX off the axis), never backed off as a stall. At Keeper
# Path's power 3 an opponent pushing the ball along the end wall shoved the keeper aside.
KEEPER_PRESS = True
KEEPER_PRESS_X = 0.10
KEEPER_PRESS_REACH = 0.11     # centre to centre: touching, with a few cm of play
KEEPER_PRESS_BEYOND = 0.05
KEEPER_PRESS_Y_MAX = 0.22     # the goal's half width and 2 cm: the body still covers the post
# Ours, off: the press held parallel to the goal line (movement.hold_line) rather than steered
# back onto the keeper's line, which leaves a keeper whose nose the ball turned up the field
# driving away from the wall (self-play traces, keeper_pushers). Off because self-play seeds
# 1-20 let in 34 goals with it against 21 (docs/strategy.md, "Seventh round").
KEEPER_PRESS_PARALLEL = False
# Ours: two pushers in a row (keeper_pushers, all_chase) outpush one robot of ours (two at 60 %
# of our speed against one at 100 %), a robot as fast as ours stalls it. A team-mate shoving
# a wall ball along the wall into an opponent (the keeper's press is one) gets the nearest free
# player at its back, in line along the wall ASSIST_GAP from touching it, then driving into it
# (roles.row_assist): KEEPER_ASSIST for the keeper (N1), ROW_ASSIST for a field player (N2,
# N1). Only with an opponent within ASSIST_OPPONENT of the ball. KEEPER_ASSIST off (self-play
# seeds 1-20, with the parallel press: -14 goals). ROW_ASSIST on: a better goal difference on
# each of the seven seed sets it was paired on and less stuck time on the six panel ones,
# fewer goals against all_chase (docs/strategy.md, "Seventh round", "Eighth round").
KEEPER_ASSIST = False
ROW_ASSIST = True
ASSIST_REACH = 0.11           # centre to centre: the mate touches the ball (KEEPER_PRESS_REACH)
ASSIST_WALL_GAP = 0.03        # the mate's body this near the ball's wall
ASSIST_GAP = 0.01
ASSIST_LATERAL = 0.03         # in line with the mate within this to push it
ASSIST_OPPONENT = 0.13        # centre to centre
KEEPER_POST_DEPTH = 0.07           # on the keeper's line (KEEPER_LINE): no depth to correct
DO_ANGLE_TOLERANCE = math.radians(12)   # ours: Do Angle is done when within this

# The behaviour manager ends a behaviour that makes no progress (5.2.1.1): a moving command
# held this long with the robot moving less than these is "stalled".
STALL_TIME = 1.0              # ours
STALL_DISTANCE = 0.015        # ours, metres
STALL_ANGLE = math.radians(8)  # ours

# --- movement (thesis 4.3.2, Figures 4.11 to 4.14) ------------------------------------------
FORWARD_ANGLE = math.radians(15)    # 4.3.2 part two: c under 15 deg -> 8 at full power
BACKWARD_ANGLE = math.radians(165)  # 4.3.2 part two: c in 165..180 deg -> 2 at full power
FULL_POWER = 10
# Figure 4.14 (missing from the text): power by angle c for 4/6, "like a linear equation".
# The text's example "90..120 deg -> 4" is kept; its "30 deg -> about 30 %" is lowered to 2:
# the simulated motors have no dead band, so 3 turns a robot at 4.5 rad/s and, with the
# stack's ~80 ms latency, overshoots (tuned in self-play). Upper bounds in degrees.
POWER_BY_ANGLE: tuple[tuple[float, int], ...] = (
    (30.0, 2), (60.0, 2), (90.0, 3), (120.0, 4), (150.0, 5), (180.0, 6))
# Part one, run-fast switch: fast (7/9) only when nothing is this near (ours).
RUN_FAST_CLEAR_BALL = 0.12
RUN_FAST_CLEAR_ROBOT = 0.12
RUN_FAST_CLEAR_WALL = 0.14
# 7/9 turn only while the path cell is within this of the heading; beyond it the robot turns
# on the spot even when running fast (ours: a 7/9 curve cannot reach a cell behind it).
RUN_FAST_MAX_ANGLE = math.radians(75)
# Ours: a path cell between FORWARD_ANGLE and ARC_MAX_ANGLE off the heading is steered to on
# an arc (7/9, inner wheel from full power at FORWARD_ANGLE down to 0 at ARC_MAX_ANGLE) near
# the ball and walls too, where 4.3.2 stops and turns on the spot (a third of all commands).
ARC_STEERING = True
ARC_MAX_ANGLE = math.radians(60)
# Go to Destination drives backwards to a steering point more than this off the heading (ours;
# 4.3.2 only reverses from 165 deg, with 2).
REVERSE_ANGLE = math.radians(110)
# How far along the path the steering point is taken (ours: the next cell is ~5 cm away,
# shorter than the robot, so aiming at it makes the heading jitter).
PATH_LOOKAHEAD = 0.09
# A path is used only when its end is this near the goal we asked for (ours).
PATH_GOAL_MATCH = 0.10
# Go to Destination is done within this of its target (ours: about one grid cell).
ARRIVE_DISTANCE = 0.045

# --- world model (thesis 5.4) ---------------------------------------------------------------
BALL_PREDICT_TIME = 1.0       # 5.4.1: "future position of the ball (1 second later)"
BALL_STUCK_TIME = 2.0         # 5.2.2.5, 5.4.1: stuck when it has not moved for 2 s
BALL_STUCK_DISTANCE = 0.02    # ours: "not moved" means less than this in the 2 s
BALL_VELOCITY_WINDOW = 0.20   # ours: the old centre is the one this long ago
BALL_MOVING_SPEED = 0.05      # ours: slower than this, the ball has no direction line
# Ours: alpha-beta filters (tracking.py) give the velocities of the ball and of our robots and
# predict our robots to when their commands run (`lead`), in place of the two-image
# extrapolation (False: the old way, for comparison).
TRACKING_FILTER = True
TRACK_ALPHA = 0.85
TRACK_BETA = 0.6
TRACK_JUMP = 0.03             # m: a residual beyond this restarts the velocity (a bounce)

# --- roles (thesis 5.2.2) -------------------------------------------------------------------
FORWARD_ROLE_TIME = 0.500     # 5.2.2.2: "This Role takes 500ms"
WAIT_ROLE_TIME = 0.200        # 5.2.2.10: all stop 200 ms after a goal
ROLE_TIME = 0.300             # ours: the other roles give no time; a short hold
# Figure 5.10: the role manager does not choose a role while the robot's behaviour is locked.
SKIP_ROLES_WHEN_LOCKED = True
# Ours: the field players use either end as their front, the one nearer to facing the ball;
# it changes between behaviours once the ball is this far past the side.
EITHER_END = True
FRONT_HYSTERESIS = math.radians(25)
BEHIND_BALL = 0.085           # ours: the Take Score point is this far behind the ball
BEHIND_TOLERANCE = 0.045      # ours: "at" the point behind the ball
SHOOT_ALIGN = math.radians(20)    # ours: the ball is "in front" for a shot within this
SHOOT_RANGE = 0.16            # ours: and nearer than this (centre to centre)
PANIC_RANGE = 0.20            # ours: panic shoot when the ball is this near and in line
PANIC_ALIGN = math.radians(25)    # ours
# Ours: G1, G2, G3 of Figure 5.11 at y = -0.16, 0, +0.16 (posts at 0.20): 0.13 before the
# tenth round; 0.16 gained on the four sets that chose it (+26 over 460 paired matches) and
# lost 5 on the next: every set inside the noise (docs/strategy.md, "Tenth round").
GOAL_AIM_OFFSET = 0.16
DRAG_AHEAD = 0.30             # ours: Defend drags the ball toward a point this far past it
KEEP_AREA_DEPTH = 0.22        # ours: the keep area reaches this far out of the goal line
KEEP_AREA_HALF_WIDTH = 0.32   # ours: and this far either side of the goal's centre
KEEPER_LINE = 0.07            # ours: the keeper moves on x = home goal line + this
KEEPER_PARALLEL = math.radians(20)  # ours: "parallel to the goal line" within this
# Keeper clearance (ours): a ball this far behind the keeper's line, in the goal mouth, is
# cleared by the keeper from inside the goal (see roles.keeper_clearance).
KEEPER_CLEAR_BEHIND_LINE = 0.02
KEEPER_CLEAR_BEHIND = 0.065     # the keeper's point this far behind the ball (centres)
KEEPER_CLEAR_DEPTH_MIN = 0.04   # and at least this deep in the goal
KEEPER_CLEAR_SIDE_MARGIN = 0.045  # keeper centre this far inside the goal's side walls
KEEPER_CLEAR_PASS = 0.075       # passing the ball this far to its side (centres)
KEEPER_CLEAR_LATERAL = 0.03     # "behind the ball" within this sideways
KEEPER_CLEAR_OPPONENT = 0.15    # no clearance with an opponent this near the ball (centres)
# Ours (roles.keeper_room): a ball in our mouth behind the keeper's line is the keeper's; the
# field players' roles wait for it this far in front of the goal line (the keep area's depth
# and a robot's half), where chasing it pressed the keeper into the goal. Off: self-play +3 on
# seeds 1-20 and +16 on 541-560, but -7 on the full stack and -5 against the release on the
# fresh seeds 581-600 (docs/strategy.md, "Ninth round").
KEEPER_ROOM = False
KEEPER_ROOM_X = KEEP_AREA_DEPTH + COVER.body_size / 2.0
# Ours (roles.keeper_place): with the ball lying (pinned) on or behind the keeper's line in
# the mouth, the keeper's place is in front of it, this far from touching, not on its line
# (where it pushed the ball over the goal line on its way). Off: self-play seeds 1-20 -1
# (for any such ball, pinned or not: -15; docs/strategy.md, "Ninth round").
KEEPER_SHIELD = False
KEEPER_SHIELD_GAP = 0.01
# Ours (roles.crease_guard): our field players keep their centres out of a crease in front of
# our goal, CREASE_X from the goal line (the keeper's line and a robot's width: no field player
# beside or behind the keeper) and CREASE_HALF_WIDTH either side (the goal and a robot's half):
# in the goals against, two or three of ours crowded the mouth and pushed the ball in.
CREASE = False
CREASE_X = KEEPER_LINE + COVER.body_size
CREASE_HALF_WIDTH = FIELD.goal_width / 2.0 + COVER.body_size / 2.0
CREASE_MARGIN = 0.02          # m outside the crease's edge a leaving robot aims for
BALL_RADIUS = BALL.diameter / 2.0   # the shared geometry (43 mm ball)
ROBOT_RADIUS = COVER.body_size / 2.0  # the shared geometry (a 10 cm round robot)
TURN_REACH = 0.12             # ours: a spinning robot hits a ball this near (centres)
CORNER_WALL_MARGIN = 0.05     # ours: targets stay this far inside the walls (5.2.2.5)
CORNER_BEHIND = 0.075         # ours: the Ball in Corner point this far behind the ball
CORNER_PUSH_BACK = 0.30       # ours: within this of their end a side-wall ball goes back
# Ours: a Take Corner robot touching a wall ball from the wrong side steps off the wall and
# back (GIVE_WAY_OFF from the wall's line through the ball, GIVE_WAY_BACK against the push)
# instead of spinning: a round robot's spin barely moves a ball (pymunk's robot-ball
# friction is 0.03), and while it spins the opponent on the ball pushes unopposed.
CORNER_GIVE_WAY = True
GIVE_WAY_OFF = 0.14
GIVE_WAY_BACK = 0.10
TAKE_ENEMY_BEHIND = 0.10      # ours: Take Ball target distance from the ball (5.2.2.7)
LABEL_HYSTERESIS = 0.05      # ours: labels by side keep within this of y = 0 (5.3)
# Ours: an opponent this near the ball (centres) takes it (5.3), when it is also nearer than
# our robots and the ball is stuck (5.4.1): a ball rolling past an opponent is not taken.
OPPONENT_NEAR = 0.08
# Ours: N2 follows up in their half as a second attacker (roles.follow_up).
FOLLOW_UP = True
FOLLOW_UP_X = 0.0             # ball beyond this x
FOLLOW_BEHIND = 0.22          # m behind the ball (from the aim)
FOLLOW_SIDE = 0.14            # m to its side
FOLLOW_TAKE = 0.14            # a ball this near (centres), with the robot behind it, it plays
# N2 joins a ball pinned for PIN_TIME, not only a stuck one (self-play, 240 matches: goal
# difference +47; full stack, held-out seeds 401-420: +25 over the panel, and the release +5;
# docs/strategy.md, fifth round).
FOLLOW_JOIN_PINNED = True
# Ours: a stuck ball this near (centres) is driven through (roles.push_through), not circled.
PUSH_THROUGH = True
PUSH_REACH = 0.14
# Ours (roles.slip_past): a pinned ball with an opponent touching it (centres nearer than
# SLIP_TOUCH) within acos(SLIP_AHEAD_COS) of the push's way is pushed across its face.
# Off: self-play +17 on the tuning seeds, full stack -16 on held-out seeds 401-420 (not
# kept; docs/strategy.md, fifth round).
SLIP_PAST = False
SLIP_TOUCH = 0.10             # robot radius + ball radius and 2.9 cm of play
SLIP_AHEAD_COS = 0.5          # 60 deg
SLIP_TIE = 0.2                # |cos| below this: neither side is nearer the push
SLIP_WALL = 0.05              # m: a ball centre this near a wall is against it (no slip)
# Ours: push-through's shove is held on its line: straight on within SHOVE_DEADBAND, else
# an arc whose inner wheel runs SHOVE_GAIN power steps per degree slower (not below
# SHOVE_MIN_POWER) up to ARC_MAX_ANGLE. At a wall (a ball centre within WALL_SHOVE_BAND of
# it) the shove runs parallel to the wall, the robot touching it (WALL_SHOVE). In the
# simulator a robot 10 deg into the wall moved a ball held by a 60 %-speed opponent at
# 1.7 cm/s, one held parallel at 20-25 cm/s. With CORNER_GIVE_WAY, full stack on held-out
# seeds 501-520: stuck 36.0 -> 31.9 %, goals even in paired matches (docs/strategy.md,
# sixth round).
SHOVE = True
SHOVE_DEADBAND = math.radians(2)
SHOVE_GAIN = 0.5
SHOVE_MIN_POWER = 5
WALL_SHOVE = True
WALL_SHOVE_BAND = 0.04
WALL_SHOVE_GAP = 0.002        # m between the shoving robot's body and the wall
PIN_DISTANCE = 0.04           # "pinned": within this of one spot ...
PIN_TIME = 1.0                # ... for this long (s)
WAIT_H1 = 0.30                # ours: Wait Ball target h1 ahead of the ball (5.2.2.8)
WAIT_H2 = 0.15                # ours: Wait Ball target h2 behind the ball (5.2.2.8)
WAIT_COVER_X = -0.20          # ours: with the ball at x below this, N2 covers our goal
WAIT_COVER_D = 0.16           # ours: ... this far from the ball toward our goal's centre
WAIT_COVER_KEEPER_GAP = 0.10  # ours: ... but this far in front of the keeper's line
WAIT_SAFE_AREA = 0.15         # ours: the waiting point holds while the ball stays this near
WAIT_MIN_BALL_DISTANCE = 0.20  # ours: a waiting point keeps this far from the ball
HIT_TOLERANCE = 0.500         # 5.2.2.9: "time tolerance of 500 ms for interception"
HIT_HORIZON = 2.0             # ours: interceptions further ahead than this are not waited for
BALL_LEAD_MAX = 0.4           # ours: approach a moving ball where it will be, <= this far ahead (s)
ROBOT_SHOOT_SPEED = 0.6       # ours: robot speed at way 8 power 10 (m/s), for 5.2.2.9
FORMATION_MID_X = -0.18       # ours: "the middle side of the field" (5.2.2.6)
FORMATION_MID_Y = 0.35        # ours
GOAL_JUMP = 0.40              # ours: a ball that jumps this far to the centre spot was reset
# Ours: after a goal the referee puts the ball on the centre spot (the simulator: 1 s later,
# robots where they are). With this on, after a goal against us the field player nearer the
# centre waits in formation KICKOFF_BEHIND behind the spot facing the enemy goal (the other
# keeps its formation point), so the restart's first push is ours. After our own goal the
# thesis's side points stay: from their half a robot would cross the spot as the ball lands.
KICKOFF_READY = False
KICKOFF_BEHIND = 0.12         # m to the spot: a robot and a ball (0.0715) apart + 5 cm

# --- safety (thesis 3.3.3 and INTERFACES.md) ------------------------------------------------
# Ours: our robots' poses are extrapolated this far before choosing their commands (node
# parameter `lead`): the stack's image-to-air latency (soccer-match: ~75 ms at the median)
# plus the motors' response (0.1 s time constant in the simulator); tuned in self-play.
CONTROL_LEAD = 0.12
MAX_AGE = 0.5                 # ours: nothing older than this is acted on (node parameter)

# --- manager: applicability and reward (thesis 5.2.1.1) ------------------------------------
# The behaviour manager "calculates the applicability and reward for all behaviors": when the
# role's choice does not apply, it starts the applicable behaviour the role offers
# (roles.OFFERED) with the highest reward (behaviours.choose). The text gives no formula:
# every number below is ours. Self-play on the tuning seeds 1-20 against the panel: 87:72 on
# against 80:86 off, even against the release (docs/strategy.md).
APPLICABILITY = True
APPLY_SHOOT_RANGE = PANIC_RANGE        # Shoot: the ball this near (centres) ...
APPLY_SHOOT_ALIGN = PANIC_ALIGN        # ... and this near the heading (the panic shot's cone)
APPLY_FORWARD_TURN_REACH = 0.16        # a forward turn's circle (a robot wide) reaches this far
APPLY_OPPONENT_AT_BALL = 0.15          # "an opponent at the ball" (centres): Opponent Turns
# Rewards on one scale: a shot straight at the enemy goal 1, Stop 0 (ball movers are scaled
# by how well they push the ball toward the goal, so they go negative toward ours).
REWARD_SHOOT = 1.0
REWARD_TURN = 0.8                      # a spin's kick is less sure than a shot
REWARD_FORWARD_TURN = 0.7              # a forward turn's still less (it drives a circle)
REWARD_GO_TO = 0.4                     # placing moves no ball: below any good push
REWARD_DO_ANGLE = 0.3
REWARD_KEEPER_PATH = 0.4
REWARD_STOP = 0.0
# Another reading of "calculates the applicability and reward for all behaviors": the role's
# choice gives way, even when it applies, to an offered behaviour worth this much more (ours).
REWARD_OVERRIDE = False
REWARD_OVERRIDE_MARGIN = 0.3
