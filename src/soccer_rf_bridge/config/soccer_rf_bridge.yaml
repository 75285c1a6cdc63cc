# soccer-rf-bridge: every parameter with its default (docs/rf_bridge.md). Use with
#   soccer-rf-bridge --ros-args --params-file soccer_rf_bridge.yaml
soccer_rf_bridge:
  ros__parameters:
    port: socket://127.0.0.1:7424   # serial device (/dev/ttyUSB0) or pyserial URL (socket://h:p)
    baud: 2400                      # bits per second, 8N1 (thesis 2.3)
    frame_format: packed            # packed: UUU + up to three robots (thesis 2.3); thesis: one
    robot_ids: [0, 1, 2]            # robots this bridge commands
    max_age: 0.06                   # s a command is repeated after it arrived; then stop triples
    max_gap: 0.09                   # s, longest planned time between two triples to one robot
    stop_frames: 3                  # stop triples sent before falling silent
    burst_frames: 2                 # most frames of saved wire time written at once (late ticks)
    tick_period: 0.0125             # scheduler timer period (s), ROS clock: one write per tick
    reconnect_max: 0.25             # longest wait between reopen tries (s)
    status_period: 1.0              # /rf/status period (s)
