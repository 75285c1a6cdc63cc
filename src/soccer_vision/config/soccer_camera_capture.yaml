# The OpenCV camera driver (python -m soccer_vision.capture, soccer-match --hardware): every
# parameter with its default. Use with --ros-args --params-file soccer_camera_capture.yaml
soccer_camera_capture:
  ros__parameters:
    device: '0'                              # OpenCV capture index, URL or video file
    width: 320                               # published image width (px)
    height: 240                              # published image height (px)
    fps: 25.0                                # requested frame rate (thesis 1.3)
    camera_info_file: ''                     # camera_calibration YAML ('': the default model)
    camera_position: [0.0, 0.0, 1.5]         # camera position in the field frame (m)
    camera_orientation: [1.0, 0.0, 0.0, 0.0]  # optical frame orientation x, y, z, w
    loop: true                               # play a video file again at its end
