# soccer-planner: every parameter with its default (docs/planner.md). Use with
#   soccer-planner --ros-args --params-file soccer_planner.yaml
soccer_planner:
  ros__parameters:
    columns: 40                         # grid columns along x (thesis 4.2)
    rows: 30                            # grid rows along y (thesis 4.2)
    robots: [0, 1, 2]                   # home robot ids to plan for
    obstacle_values: [60, 55, 50, 45]   # obstacle centre, then one value per band (thesis 4.2.3)
    band_widths: [1, 1, 1]              # cells per protection band (from robot and cell size)
    ball_is_obstacle: true              # the ball is an obstacle (thesis 4.2.3)
    potential_robot: -1                 # robot of /planner/potential; -1: the lowest planned
    max_future: 1.0                     # vision stamped further ahead of the clock is refused (s)
