# soccer-strategy: every parameter with its default (docs/strategy.md). Use with
#   soccer-strategy --ros-args --params-file soccer_strategy.yaml
soccer_strategy:
  ros__parameters:
    keeper_id: 0      # home robot that keeps goal (NK, thesis 5.3)
    max_age: 0.5      # seconds: older snapshots and paths are not acted on
    lead: 0.12        # seconds our robots' poses are extrapolated ahead (image-to-air latency)
    max_future: 1.0   # seconds: snapshots stamped further ahead of the clock are refused
