"""soccer-vision: /camera/* in, the four vision topics (+ debug image) out (INTERFACES.md).

`team` (blue or yellow) says whose robots are home (/vision/home_robots, by id); the other
team's are /vision/opponents, with their headings where their front patches are seen.

Each image is processed with the CameraInfo of the same stamp: drivers publish the info right
after the image, so an image waits for its info, or for the next image (then the latest info,
or the default camera of its size, is used). Every image gets all four outputs.

Images and infos are taken serialized (`raw`): the pipeline reads the pixels straight from
the received bytes (no message object, no copy), and an info is deserialized only when it
differs from the last one in more than its stamp. The outputs go out serialized as well
(soccer_msgs_py.wire.cdr: the bytes rclpy would make from the same messages). /vision/status and
/vision/debug_image are built only while someone listens.
"""
from __future__ import annotations

import sys

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PointStamped, PoseArray, PoseStamped
from rclpy.node import Node
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import CameraInfo, Image

from soccer_msgs_py import convert, qos, topics
from soccer_msgs_py.camera import CameraModel
from soccer_msgs_py.geometry import BALL
from soccer_msgs_py.node_runner import StartupError, declare, run_node
from soccer_msgs_py.types import Ball, RobotPose, Team
from soccer_msgs_py.wire import cdr

from .config import VisionConfig
from .params import config_to_params, params_to_config
from .pipeline import VisionPipeline, VisionResult


class VisionNode(Node):
    def __init__(self, **kwargs) -> None:
        super().__init__(topics.NodeName.VISION.value, **kwargs)
        team = declare(self, 'team', Team.BLUE.value,
                       'whose robots are home: blue or yellow (INTERFACES.md, Two teams)')
        values = {k: declare(self, k, v) for k, v in config_to_params(VisionConfig()).items()}
        try:
            self.team = Team(team)
        except ValueError:
            raise StartupError(f'team must be one of {", ".join(Team)}, got {team!r}') from None
        try:
            self.config = params_to_config(values)
        except (ValueError, TypeError) as e:
            raise StartupError(f'bad vision parameter: {e}') from e
        self.pipeline: VisionPipeline | None = None
        self._info: CameraInfo | None = None
        self._info_stamp: cdr.Stamp | None = None
        self._info_body = b''           # the last info's bytes after its stamp
        self._pose: PoseStamped | None = None
        self._camera: CameraModel | None = None
        self._pending: bytes | None = None   # a serialized image waiting for its info
        self.frames = 0
        self.pub_home = self.create_publisher(PoseArray, topics.VISION_HOME, qos.SENSOR_PUB)
        self.pub_opp = self.create_publisher(PoseArray, topics.VISION_OPPONENTS, qos.SENSOR_PUB)
        self.pub_ball = self.create_publisher(PointStamped, topics.VISION_BALL, qos.SENSOR_PUB)
        self.pub_status = self.create_publisher(
            DiagnosticArray, topics.VISION_STATUS, qos.SENSOR_PUB
        )
        self.pub_debug = self.create_publisher(Image, topics.VISION_DEBUG_IMAGE, qos.SENSOR_PUB)
        self.create_subscription(Image, topics.CAMERA_IMAGE, self._on_image, qos.SENSOR_SUB,
                                 raw=True)
        self.create_subscription(CameraInfo, topics.CAMERA_INFO, self._on_info, qos.SENSOR_SUB,
                                 raw=True)
        self.create_subscription(PoseStamped, topics.CAMERA_POSE, self._on_pose, qos.LATCHED)
        self._pipeline_for(CameraModel.default())  # builds the colour table now, not on frame 1
        self.get_logger().info(f'vision ready (team {self.team}, mode {self.config.mode})')

    # --- camera -----------------------------------------------------------------------------
    def _pipeline_for(self, cam: CameraModel) -> VisionPipeline:
        if self.pipeline is None:
            self.pipeline = VisionPipeline(cam, self.config, self.team)
        elif cam != self.pipeline.camera:
            self.pipeline.set_camera(cam)
        return self.pipeline

    def _camera_for(self, img: cdr.ImageFields) -> tuple[CameraModel, list[str]]:
        notes: list[str] = []
        if self._camera is None and self._info is not None:
            try:
                self._camera = convert.info_to_camera(self._info, self._pose)
            except ValueError as e:
                notes.append(f'bad camera info: {e}')
        cam = self._camera
        if cam is None or cam.width != img.width or cam.height != img.height:
            if cam is not None:
                notes.append('camera info size differs from the image: default camera used')
            cam = CameraModel.default(img.width, img.height)
            if self._pose is not None:
                p, o = self._pose.pose.position, self._pose.pose.orientation
                cam = cam.with_pose((p.x, p.y, p.z), (o.x, o.y, o.z, o.w))
        return cam, notes

    def _on_pose(self, msg: PoseStamped) -> None:
        self._pose = msg
        self._camera = None

    def _on_info(self, data: bytes) -> None:
        body = data[12:]
        if self._info is None or body != self._info_body:  # more than the stamp changed
            self._info = deserialize_message(data, CameraInfo)
            self._info_body = body
            self._camera = None
        self._info_stamp = cdr.header_stamp(data)
        if self._pending is not None and cdr.header_stamp(self._pending) == self._info_stamp:
            img, self._pending = self._pending, None
            self._process(img)

    def _on_image(self, data: bytes) -> None:
        if self._pending is not None:  # its info never came: use what we have
            img, self._pending = self._pending, None
            self._process(img)
        if self._info is not None and self._info_stamp == cdr.header_stamp(data):
            self._process(data)  # the info came first
        else:
            self._pending = data

    # --- processing -------------------------------------------------------------------------
    def _process(self, data: bytes) -> None:
        ns = cdr.stamp_to_ns(cdr.header_stamp(data))
        try:
            _, img, rgb = convert.cdr_to_image(data)
        except ValueError as e:
            self.get_logger().warning(str(e), throttle_duration_sec=5.0)
            # still one answer per image: nothing seen
            lost = [RobotPose.lost() for _ in topics.ROBOT_IDS]
            self.pub_home.publish(convert.home_to_cdr(lost, ns))
            self.pub_opp.publish(convert.opponents_to_cdr([], ns))
            self.pub_ball.publish(convert.ball_to_cdr(Ball(), ns))
            self._publish_status(ns, None, [str(e)])
            return
        cam, notes = self._camera_for(img)
        pipe = self._pipeline_for(cam)
        res = pipe.process(rgb)
        self.frames += 1
        self.pub_home.publish(convert.home_to_cdr(res.home, ns))
        # an opponent's heading where its front patches were seen, else the identity
        self.pub_opp.publish(convert.poses_to_cdr(
            [(x, y, 0.0 if h is None else h)
             for (x, y), h in zip(res.opponents, res.opponent_headings)], ns))
        self.pub_ball.publish(convert.ball_to_cdr(res.ball, ns, BALL.centre_height))
        self._publish_status(ns, res, notes)
        if self.pub_debug.get_subscription_count() > 0:
            from .debug import draw_debug
            self.pub_debug.publish(convert.image_to_cdr(draw_debug(rgb, res, cam), ns))

    def _publish_status(self, ns: int, res: VisionResult | None, notes: list[str]) -> None:
        if self.pub_status.get_subscription_count() == 0:
            return  # volatile and for people: nothing to build when nobody listens
        errors = (list(res.errors) if res else []) + notes
        values = [('frames', str(self.frames))]
        if res is not None:
            values.append(('processing_ms', f'{res.seconds * 1000:.3f}'))
            values += [(k, str(v)) for k, v in res.counts.items()]
        values += [('error', e) for e in errors]
        st = cdr.StatusFields(level=_WARN if errors else _OK, name='soccer_vision',
                              message='; '.join(errors) if errors else 'ok',
                              hardware_id='camera', values=values)
        self.pub_status.publish(cdr.encode_diagnostic_array(cdr.ns_to_stamp(ns),
                                                            topics.FIELD_FRAME, [st]))


_OK, _WARN = DiagnosticStatus.OK[0], DiagnosticStatus.WARN[0]   # level is a byte


def main() -> None:
    sys.exit(run_node(VisionNode))
