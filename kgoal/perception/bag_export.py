"""A folder of frames written as a ROS 2 bag, laid out as an RGB-D camera driver publishes it.

Colour on `/camera/color/image_raw` (or its `/compressed` JPEG), `camera_info` beside it, depth
aligned to the colour on `/camera/aligned_depth_to_color/image_raw`, and `/tf_static` from
`world` through `camera_link` to `camera_color_optical_frame` (ROS's body-to-optical turn). It lets
kgoal's rendered demonstrations be replayed with ROS tools, and the bag reader be tested on
bags whose truth is known.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum
from pathlib import Path

import numpy as np

from kgoal.model.errors import KGoalError
from kgoal.perception.camera import Camera
from kgoal.perception.recording import frames
from kgoal.world.frames import Pose, chain, invert

WORLD, BODY, OPTICAL = "world", "camera_link", "camera_color_optical_frame"
JPEG_QUALITY = 95
BODY_TO_OPTICAL: Pose = ((0.0, 0.0, 0.0), (-0.5, 0.5, -0.5, 0.5))  # x right, y down, z ahead


class Storage(Enum):
    MCAP = "mcap"
    SQLITE3 = "sqlite3"


@dataclass(frozen=True)
class BagLayout:
    """What the bag holds: the colour encoding (rgb8, bgr8, mono8, or jpeg for a
    CompressedImage), the depth encoding (16UC1 millimetres, 32FC1 metres, or None for none)
    and whether the camera's pose is in /tf_static."""

    colour: str = "rgb8"
    depth: str | None = "16UC1"
    tf: bool = True
    colour_topic: str = "/camera/color/image_raw"
    info_topic: str = "/camera/color/camera_info"
    depth_topic: str = "/camera/aligned_depth_to_color/image_raw"

    @property
    def compressed(self) -> bool:
        return self.colour == "jpeg"


def write_bag(recording: str | Path, camera: Camera, bag: str | Path, storage: Storage = Storage.MCAP,
              layout: BagLayout = BagLayout(), fps: float = 10.0) -> Path:
    """Write the frames of `recording` (a folder kgoal observes) as a ROS 2 bag at `bag`."""
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_HUMBLE)
    plugin = {Storage.MCAP: StoragePlugin.MCAP, Storage.SQLITE3: StoragePlugin.SQLITE3}[storage]
    messages = _Messages(store)
    colour_topic = layout.colour_topic + ("/compressed" if layout.compressed else "")
    with Writer(Path(bag), version=9, storage_plugin=plugin) as writer:
        colour = writer.add_connection(colour_topic, messages.colour_type(layout), typestore=store)
        info = writer.add_connection(layout.info_topic, "sensor_msgs/msg/CameraInfo", typestore=store)
        depth = writer.add_connection(layout.depth_topic, "sensor_msgs/msg/Image", typestore=store) \
            if layout.depth else None
        if layout.tf:
            tf = writer.add_connection("/tf_static", "tf2_msgs/msg/TFMessage", typestore=store)
            writer.write(tf, 0, messages.tf((camera.position, camera.orientation)))
        for frame in frames(recording, fps):
            ns = int(round(frame.time * 1e9)) + 1
            writer.write(colour, ns, messages.colour(frame.image, ns, layout))
            writer.write(info, ns, messages.info(camera, ns))
            if depth is not None:
                if frame.depth is None:
                    raise KGoalError(f"{frame.source} has no depth to write to the bag")
                writer.write(depth, ns, messages.depth(frame.depth, ns, layout.depth))
    return Path(bag)


class _Messages:
    """Serialised sensor_msgs and tf2_msgs messages."""

    def __init__(self, store):
        self.store = store
        self.t = store.types

    def _header(self, ns: int, frame: str = OPTICAL):
        return self.t["std_msgs/msg/Header"](stamp=self.t["builtin_interfaces/msg/Time"](
            sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000), frame_id=frame)

    def _cdr(self, message) -> bytes:
        return bytes(self.store.serialize_cdr(message, message.__msgtype__))

    @staticmethod
    def colour_type(layout: BagLayout) -> str:
        return "sensor_msgs/msg/CompressedImage" if layout.compressed else "sensor_msgs/msg/Image"

    def _image(self, pixels: np.ndarray, encoding: str, ns: int) -> bytes:
        height, width = pixels.shape[:2]
        data = np.ascontiguousarray(pixels).view(np.uint8).reshape(-1)
        return self._cdr(self.t["sensor_msgs/msg/Image"](
            header=self._header(ns), height=height, width=width, encoding=encoding, is_bigendian=0,
            step=data.size // height, data=data))

    def colour(self, rgb: np.ndarray, ns: int, layout: BagLayout) -> bytes:
        import cv2

        if layout.compressed:
            bgr = cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR)
            _, data = cv2.imencode(".jpg", bgr, (cv2.IMWRITE_JPEG_QUALITY, JPEG_QUALITY))
            return self._cdr(self.t["sensor_msgs/msg/CompressedImage"](
                header=self._header(ns), format="jpeg", data=data.reshape(-1)))
        pixels = {"rgb8": lambda: rgb, "bgr8": lambda: rgb[:, :, ::-1],
                  "mono8": lambda: cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY)}[layout.colour]()
        return self._image(pixels, layout.colour, ns)

    def depth(self, metres: np.ndarray, ns: int, encoding: str) -> bytes:
        if encoding == "16UC1":
            pixels = np.round(np.nan_to_num(metres, nan=0.0) * 1000).clip(0, 65535).astype("<u2")
        else:
            pixels = metres.astype("<f4")
        return self._image(pixels, encoding, ns)

    def info(self, camera: Camera, ns: int) -> bytes:
        t = self.t
        distortion = np.array(camera.distortion, dtype=np.float64)
        k = camera.matrix
        p = np.hstack((k, np.zeros((3, 1))))
        return self._cdr(t["sensor_msgs/msg/CameraInfo"](
            header=self._header(ns), height=camera.height, width=camera.width, distortion_model="plumb_bob",
            d=distortion, k=k.reshape(-1), r=np.eye(3).reshape(-1), p=p.reshape(-1), binning_x=0, binning_y=0,
            roi=t["sensor_msgs/msg/RegionOfInterest"](x_offset=0, y_offset=0, height=0, width=0,
                                                       do_rectify=False)))

    def tf(self, optical: Pose) -> bytes:
        """world -> camera_link -> optical frame, so that a reader has to chain them."""
        t = self.t
        body = chain(optical, invert(BODY_TO_OPTICAL))

        def stamped(parent: str, child: str, pose: Pose):
            (x, y, z), (qx, qy, qz, qw) = pose
            return t["geometry_msgs/msg/TransformStamped"](
                header=self._header(0, parent), child_frame_id=child,
                transform=t["geometry_msgs/msg/Transform"](
                    translation=t["geometry_msgs/msg/Vector3"](x=x, y=y, z=z),
                    rotation=t["geometry_msgs/msg/Quaternion"](x=qx, y=qy, z=qz, w=qw)))
        return self._cdr(t["tf2_msgs/msg/TFMessage"](transforms=[
            stamped(WORLD, BODY, body), stamped(BODY, OPTICAL, BODY_TO_OPTICAL)]))
