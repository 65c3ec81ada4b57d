"""Write a run to MCAP with Foxglove protobuf schemas and JSON channels (see ``topics``).

Messages go into zstd chunks; a chunk is closed and flushed to disk when a message arrives
``flush_period_s`` of log time after the last flush (messages of one time stay together), so a
killed process leaves a file readable up to its last chunk (``ovnav.recording.reader``). ``close()`` writes the summary and footer; the file is written
under its final name from the start (a partial recording is the point), never silently replaced.
"""

import math
from pathlib import Path
from typing import Any

import cv2
import numpy as np
from foxglove_schemas_protobuf.CompressedImage_pb2 import CompressedImage
from foxglove_schemas_protobuf.FrameTransform_pb2 import FrameTransform
from foxglove_schemas_protobuf.PackedElementField_pb2 import PackedElementField
from foxglove_schemas_protobuf.PointCloud_pb2 import PointCloud
from foxglove_schemas_protobuf.PoseInFrame_pb2 import PoseInFrame
from foxglove_schemas_protobuf.RawImage_pb2 import RawImage
from mcap.writer import CompressionType, Writer
from mcap_protobuf.schema import build_file_descriptor_set

from ovnav.console import to_json
from ovnav.errors import UserError
from ovnav.recording import topics as T

_PROTO_TOPICS = {T.RGB: CompressedImage, T.GOAL_MASK: RawImage, T.DEPTH: RawImage, T.LIDAR: PointCloud,
                 T.TF: FrameTransform, T.POSE: PoseInFrame}


def _stamp(msg_time, t_ns: int) -> None:
    msg_time.seconds, msg_time.nanos = divmod(int(t_ns), 1_000_000_000)


def _yaw_quaternion(q, yaw_rad: float) -> None:
    q.x, q.y, q.z, q.w = 0.0, 0.0, math.sin(yaw_rad / 2), math.cos(yaw_rad / 2)


class Recorder:
    """``with Recorder(path) as rec: rec.write_step(t_ns, obs, info)``."""

    def __init__(self, path: str | Path, flush_period_s: float = 1.0, jpeg_quality: int = 85,
                 chunk_size: int = 4 << 20):
        self.path = Path(path)
        if self.path.suffix != ".mcap":
            raise UserError(f"--record {self.path}: the file name must end in .mcap")
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._file = open(self.path, "wb")
        self._writer = Writer(self._file, chunk_size=chunk_size, compression=CompressionType.ZSTD)
        self._writer.start(profile="", library="ovnav")
        self.flush_period_ns = int(flush_period_s * 1e9)
        self.jpeg_quality = jpeg_quality
        self._channels: dict[str, int] = {}
        self._last_flush_ns: int | None = None
        self.messages = 0

    def __enter__(self) -> "Recorder":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def _channel(self, topic: str) -> int:
        if topic not in self._channels:
            if topic in _PROTO_TOPICS:
                cls = _PROTO_TOPICS[topic]
                schema = self._writer.register_schema(cls.DESCRIPTOR.full_name, "protobuf",
                                                      build_file_descriptor_set(cls).SerializeToString())
                encoding = "protobuf"
            else:
                schema = self._writer.register_schema(topic.strip("/"), "jsonschema", b'{"type": "object"}')
                encoding = "json"
            self._channels[topic] = self._writer.register_channel(topic, encoding, schema)
        return self._channels[topic]

    def write(self, topic: str, message: Any, t_ns: int) -> None:
        """One message: a Foxglove protobuf for the image/cloud/tf topics, a JSON-able dict otherwise."""
        data = message.SerializeToString() if topic in _PROTO_TOPICS else to_json(message).encode()
        t_ns = int(t_ns)
        if self._last_flush_ns is None:
            self._last_flush_ns = t_ns
        elif t_ns - self._last_flush_ns >= self.flush_period_ns:
            self._writer.flush()  # before the first message of a new time: a step never spans two chunks
            self._last_flush_ns = t_ns
        self._writer.add_message(self._channel(topic), log_time=t_ns, data=data, publish_time=t_ns)
        self.messages += 1

    # --- typed helpers -------------------------------------------------------------------

    def write_rgb(self, rgb: np.ndarray, t_ns: int) -> None:
        ok, jpeg = cv2.imencode(".jpg", cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR),
                                [cv2.IMWRITE_JPEG_QUALITY, self.jpeg_quality])
        msg = CompressedImage(frame_id=T.CAMERA_FRAME, data=jpeg.tobytes(), format="jpeg")
        _stamp(msg.timestamp, t_ns)
        self.write(T.RGB, msg, t_ns)

    def write_mask(self, mask: np.ndarray, t_ns: int) -> None:
        """(H, W) 0/1 goal mask as mono8 0/255."""
        image = (np.asarray(mask) > 0).astype(np.uint8) * 255
        msg = RawImage(frame_id=T.CAMERA_FRAME, width=image.shape[1], height=image.shape[0], encoding="mono8",
                       step=image.shape[1], data=image.tobytes())
        _stamp(msg.timestamp, t_ns)
        self.write(T.GOAL_MASK, msg, t_ns)

    def write_depth(self, depth_m: np.ndarray, t_ns: int) -> None:
        depth = np.ascontiguousarray(depth_m, "<f4")
        msg = RawImage(frame_id=T.CAMERA_FRAME, width=depth.shape[1], height=depth.shape[0], encoding="32FC1",
                       step=4 * depth.shape[1], data=depth.tobytes())
        _stamp(msg.timestamp, t_ns)
        self.write(T.DEPTH, msg, t_ns)

    def write_points(self, points: np.ndarray, t_ns: int, frame_id: str = T.BASE_FRAME) -> None:
        """(N, 4) float32 x, y, z, intensity."""
        cloud = np.ascontiguousarray(points, "<f4").reshape(-1, 4)
        msg = PointCloud(frame_id=frame_id, point_stride=16, data=cloud.tobytes())
        msg.pose.orientation.w = 1.0
        for i, name in enumerate(("x", "y", "z", "intensity")):
            msg.fields.append(PackedElementField(name=name, offset=4 * i, type=PackedElementField.FLOAT32))
        _stamp(msg.timestamp, t_ns)
        self.write(T.LIDAR, msg, t_ns)

    def write_pose(self, x_m: float, y_m: float, yaw_rad: float, t_ns: int) -> None:
        tf = FrameTransform(parent_frame_id=T.ODOM_FRAME, child_frame_id=T.BASE_FRAME)
        _stamp(tf.timestamp, t_ns)
        tf.translation.x, tf.translation.y = x_m, y_m
        _yaw_quaternion(tf.rotation, yaw_rad)
        self.write(T.TF, tf, t_ns)
        pose = PoseInFrame(frame_id=T.ODOM_FRAME)
        _stamp(pose.timestamp, t_ns)
        pose.pose.position.x, pose.pose.position.y = x_m, y_m
        _yaw_quaternion(pose.pose.orientation, yaw_rad)
        self.write(T.POSE, pose, t_ns)

    def write_observation(self, obs: dict[str, Any], t_ns: int) -> None:
        """Whatever of rgb, goal_mask, depth_m, lidar_points, odometry and hazards ``obs`` holds."""
        if "rgb" in obs:
            self.write_rgb(obs["rgb"], t_ns)
        if "goal_mask" in obs:
            self.write_mask(obs["goal_mask"], t_ns)
        if obs.get("depth_m") is not None:
            self.write_depth(obs["depth_m"], t_ns)
        if obs.get("lidar_points") is not None:
            self.write_points(obs["lidar_points"], t_ns)
        if "odom.x_m" in obs:
            self.write_pose(obs["odom.x_m"], obs["odom.y_m"], obs["odom.yaw_rad"], t_ns)
        if "hazards" in obs:
            self.write(T.HAZARDS, {"hazards": [list(h) for h in obs["hazards"]], "bump": bool(obs.get("hazard.bump")),
                                   "cliff": bool(obs.get("hazard.cliff"))}, t_ns)

    def close(self) -> None:
        if not self._file.closed:
            self._writer.finish()
            self._file.close()

