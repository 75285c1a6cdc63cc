# Every parameter of soccer-sim with its default. Use: soccer-sim --ros-args --params-file F
soccer_sim:
  ros__parameters:
    seed: 1                      # seed of the world (kickoff, opponents) and of the noise
    opponent: chasers            # opponent policy (docs/sim.md): idle, chasers, ..., radio
    width: 320                   # image width (px)
    height: 240                  # image height (px)
    camera_rate: 25.0            # images per sim second (thesis 1.3: 25)
    camera_height: 1.5           # camera above the centre spot (m)
    real_time_factor: 1.0        # sim seconds per wall second (without lockstep)
    lockstep: false              # move only when step_frame() is called (in-process runner)
    clock_period: 0.005          # sim seconds between /clock messages
    wall_period: 0.005           # wall seconds between loop ticks
    start_image_subscribers: 0   # time starts once this many readers of the image are matched
    start_clock_subscribers: 0   # time starts once this many readers of /clock are matched
    start_timeout: 30.0          # wall seconds to wait for those readers before starting anyway
    rf_host: 127.0.0.1           # address of the RF receiver socket
    rf_port: 7424                # TCP port of the RF receiver (0: any free one)
    rf_port_opponent: 7425       # the yellow team's RF receiver, with opponent:=radio (0: any)
    top_speed: 0.6               # wheel speed at power 10 (m/s)
    motor_tau: 0.1               # motor time constant (s)
    opponent_speed: 0.6          # opponents' top speed as a fraction of top_speed
    restart_delay: 1.0           # from a goal to the ball on the centre spot (s)
    kickoff_jitter: 0.01         # random kickoff offsets (m)
    free_ball_after: 10.0        # seconds a ball may stay put before a free ball (0: never)
    noise: 2.0                   # pixel noise standard deviation (grey levels)
    gain: 1.0                    # lighting gain
    colour_cast: [1.0, 1.0, 1.0] # R, G, B gains
    blur: 0.0                    # Gaussian blur sigma (px)
    distortion_k1: 0.0           # plumb_bob k1
    distortion_k2: 0.0           # plumb_bob k2
    distortion_p1: 0.0           # plumb_bob p1
    distortion_p2: 0.0           # plumb_bob p2
    distortion_k3: 0.0           # plumb_bob k3
