"""A camera driver on OpenCV capture, for `soccer-match --hardware` (a real overhead camera).

    python -m soccer_vision.capture --ros-args -p device:=0 -p width:=320 -p height:=240

Publishes what the simulator publishes in its place (INTERFACES.md, "The camera"):
/camera/image_raw (rgb8), /camera/camera_info right after each image with the same stamp, and
/camera/pose (latched). Intrinsics and distortion come from a calibration file in the ROS
camera_calibration YAML format (`camera_info_file`), or else the default camera model at the
capture's resolution; the pose from the `camera_*` parameters (default: 1.5 m above the
centre spot, looking straight down, image x along field +x).

Frames are grabbed in a thread (a blocking read must not stall the executor) and stamped with
the node's clock at the grab.
"""
from __future__ import annotations

import sys
import threading
import time

import numpy as np
from geometry_msgs.msg import PoseStamped
from rclpy.node import Node
from sensor_msgs.msg import CameraInfo, Image

from soccer_msgs_py import topics
from soccer_msgs_py.camera import DEFAULT_HEIGHT, DEFAULT_QUATERNION, DEFAULT_RATE_HZ, CameraModel
from soccer_msgs_py.convert import camera_pose_msg, camera_to_info, image_to_msg
from soccer_msgs_py.node_runner import StartupError, declare, run_node
from soccer_msgs_py.qos import LATCHED, SENSOR_PUB


def load_camera_info_yaml(path: str, width: int, height: int) -> CameraModel:
    """A CameraModel from a camera_calibration YAML (camera_matrix, distortion_coefficients)."""
    import yaml
    try:
        with open(path) as f:
            data = yaml.safe_load(f)
        k = [float(v) for v in data['camera_matrix']['data']]
        d = [float(v) for v in data.get('distortion_coefficients', {}).get('data', [])] + [0.0] * 5
        w = int(data.get('image_width', width))
        h = int(data.get('image_height', height))
    except (OSError, KeyError, TypeError, ValueError, yaml.YAMLError) as e:
        raise StartupError(f'cannot read camera_info_file {path}: {e}') from None
    return CameraModel(w, h, k[0], k[4], k[2], k[5], tuple(d[:5]))


def open_capture(device: str, width: int, height: int, fps: float):
    import cv2
    src: int | str = int(device) if device.strip().isdigit() else device
    cap = cv2.VideoCapture(src)
    if not cap.isOpened():
        raise StartupError(f'cannot open camera {device!r} (OpenCV VideoCapture)')
    cap.set(cv2.CAP_PROP_FRAME_WIDTH, width)
    cap.set(cv2.CAP_PROP_FRAME_HEIGHT, height)
    cap.set(cv2.CAP_PROP_FPS, fps)
    return cap


def to_rgb(frame: np.ndarray, width: int, height: int) -> np.ndarray:
    """A BGR capture frame as contiguous RGB at the published size."""
    if frame.ndim == 3 and frame.shape[2] == 4:
        frame = frame[:, :, :3]
    import cv2
    if frame.ndim == 2:
        frame = cv2.cvtColor(frame, cv2.COLOR_GRAY2BGR)
    if frame.shape[1] != width or frame.shape[0] != height:
        frame = cv2.resize(frame, (width, height), interpolation=cv2.INTER_AREA)
    return np.ascontiguousarray(frame[:, :, ::-1])


class CaptureNode(Node):
    def __init__(self, **kwargs) -> None:
        super().__init__(topics.NodeName.CAMERA_CAPTURE.value, **kwargs)
        from rcl_interfaces.msg import ParameterDescriptor
        # An index (0) or a URL/file: either type is accepted.
        device = str(self.declare_parameter('device', '0', ParameterDescriptor(
            description='OpenCV capture index, URL or video file', dynamic_typing=True)).value)
        self.width = int(declare(self, 'width', 320, 'published image width (px)'))
        self.height = int(declare(self, 'height', 240, 'published image height (px)'))
        fps = float(declare(self, 'fps', DEFAULT_RATE_HZ, 'requested frame rate (thesis 1.3: 25)'))
        info_file = str(declare(self, 'camera_info_file', '', 'camera_calibration YAML'))
        pos = [float(v) for v in declare(self, 'camera_position', [0.0, 0.0, DEFAULT_HEIGHT],
                                         'camera position in field (m)')]
        quat = [float(v) for v in declare(self, 'camera_orientation', list(DEFAULT_QUATERNION),
                                          'optical frame orientation x, y, z, w')]
        if self.width < 16 or self.height < 16:
            raise StartupError(f'image size {self.width}x{self.height} too small')
        cam = (load_camera_info_yaml(info_file, self.width, self.height) if info_file
               else CameraModel.default(self.width, self.height))
        if (cam.width, cam.height) != (self.width, self.height):
            raise StartupError(f'camera_info_file is for {cam.width}x{cam.height}, '
                               f'not {self.width}x{self.height}')
        self.camera = cam.with_pose(pos, quat)
        self.cap = open_capture(device, self.width, self.height, fps)
        # A video file or image sequence (frame_%03d.png) is read as fast as it decodes:
        # pace it to fps like a camera. A camera index is paced by the camera itself.
        self.pace_s = 0.0 if device.strip().isdigit() else 1.0 / fps
        self.retry_s = 1.0 / fps  # after a failed read, try again one frame later
        self.loop = bool(declare(self, 'loop', True, 'play a video file again at its end'))
        self.pub_image = self.create_publisher(Image, topics.CAMERA_IMAGE, SENSOR_PUB)
        self.pub_info = self.create_publisher(CameraInfo, topics.CAMERA_INFO, SENSOR_PUB)
        self.pub_pose = self.create_publisher(PoseStamped, topics.CAMERA_POSE, LATCHED)
        self.pub_pose.publish(camera_pose_msg(self.camera, self.get_clock().now().to_msg()))
        self.failures = 0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._grab_loop, daemon=True)
        self._thread.start()

    def _grab_loop(self) -> None:
        while not self._stop.is_set():
            t0 = time.monotonic()
            ok, frame = self.cap.read()
            if (not ok or frame is None) and self.pace_s and self.loop:
                import cv2
                self.cap.set(cv2.CAP_PROP_POS_FRAMES, 0)  # a video file: play it again
                ok, frame = self.cap.read()
            if not ok or frame is None:
                self.failures += 1
                if self.failures in (1, 25) or self.failures % 250 == 0:
                    self.get_logger().warning(f'camera read failed ({self.failures} times)')
                self._stop.wait(self.retry_s)
                continue
            stamp = self.get_clock().now().to_msg()
            rgb = to_rgb(frame, self.width, self.height)
            try:
                self.pub_image.publish(image_to_msg(rgb, stamp))
                self.pub_info.publish(camera_to_info(self.camera, stamp))
            except Exception:  # context shut down under us while stopping
                return
            if self.pace_s:
                self._stop.wait(max(0.0, self.pace_s - (time.monotonic() - t0)))

    def destroy_node(self) -> None:
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(timeout=2.0)
        self.cap.release()
        super().destroy_node()



def main() -> None:
    sys.exit(run_node(CaptureNode, prog='soccer-camera-capture'))


if __name__ == '__main__':
    main()
