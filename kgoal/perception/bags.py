"""ROS 2 bags as recordings: an RGB-D camera driver's colour, aligned depth and camera_info.

Read with `rosbags` (pure Python; MCAP and sqlite3 storage), so ROS need not be installed. The
colour topic is a `sensor_msgs/Image` (rgb8, bgr8, rgba8, bgra8, mono8) or
`sensor_msgs/CompressedImage`; the depth topic, if any, an Image in 16UC1 (millimetres) or 32FC1
(metres) aligned to the colour image (same size and intrinsics, as drivers publish it under
`aligned_depth_to_color`). The intrinsics and distortion come from the colour topic's
`camera_info` (its sibling topic, ROS's convention), so no camera file is needed; the camera's
pose in the world from `/tf_static`: the chain from the root of the tree its optical frame hangs
in (taken as the world of the marker map) down to that frame. A camera file given instead
supplies the pose. Each colour frame is paired with the depth frame nearest it in time.
"""

from __future__ import annotations

import posixpath
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from kgoal.model.errors import InputFileError
from kgoal.perception.camera import Camera
from kgoal.perception.recording import Frame
from kgoal.world.frames import Pose, chain

BAG_SUFFIXES = (".mcap", ".db3")
IMAGE, COMPRESSED = "sensor_msgs/msg/Image", "sensor_msgs/msg/CompressedImage"
CAMERA_INFO, TF = "sensor_msgs/msg/CameraInfo", "tf2_msgs/msg/TFMessage"
COLOUR_CHANNELS = {"rgb8": 3, "bgr8": 3, "rgba8": 4, "bgra8": 4, "mono8": 1}
DEPTH_TYPES = {"16UC1": np.uint16, "32FC1": np.float32}
MILLIMETRE = 0.001
MAX_DEPTH_LAG = 0.05  # seconds a depth frame may lie from its colour frame
TF_STATIC = "/tf_static"
PENDING_SECONDS = 1.0  # a colour frame waits no longer than this for a later depth frame (a stalled stream)


@dataclass(frozen=True)
class BagTopics:
    """The topics one camera was recorded on."""

    colour: str
    depth: str | None
    info: str


def is_bag(path: Path) -> bool:
    """A rosbag2 folder (metadata.yaml inside) or one storage file."""
    return (path.is_dir() and (path / "metadata.yaml").is_file()) or \
        (path.is_file() and path.suffix.lower() in BAG_SUFFIXES)


class BagRecording:
    """An open bag: its camera (intrinsics from camera_info, pose from /tf_static or as given)
    and its frames. Use as a context manager; `frames()` may be iterated once."""

    def __init__(self, path: str | Path, topics: list[str] | None = None, pose: Pose | None = None):
        self.path = Path(path)
        try:
            from rosbags.highlevel import AnyReader, AnyReaderError
            from rosbags.typesys import Stores, get_typestore
        except ImportError:
            raise InputFileError("is a ROS 2 bag, and reading one needs rosbags "
                                 "(pip install 'kgoal[ros]')", file=self.path) from None
        try:
            self._reader = AnyReader([self.path], default_typestore=get_typestore(Stores.ROS2_HUMBLE))
            self._reader.open()
        except (AnyReaderError, FileNotFoundError, OSError, ValueError, KeyError) as exc:
            raise InputFileError(f"is not a ROS 2 bag that can be read ({exc})", file=self.path) from None
        try:
            self.topics = self._choose(topics)
            self.camera = self._camera(pose)
        except BaseException:
            self._reader.close()
            raise

    def __enter__(self) -> BagRecording:
        return self

    def __exit__(self, *_) -> None:
        self._reader.close()

    # --- topics and camera ---------------------------------------------------------------------

    def _connections(self, topic: str):
        return [c for c in self._reader.connections if c.topic == topic]

    def _messages(self, *topics: str | None):
        """(topic, bag time in ns, message) on these topics, in time order (none for no topic:
        rosbags reads every topic when given no connection)."""
        connections = [c for t in topics if t for c in self._connections(t)]
        if not connections:
            return
        for connection, timestamp, raw in self._reader.messages(connections=connections):
            yield connection.topic, timestamp, self._reader.deserialize(raw, connection.msgtype)

    def _first(self, topic: str):
        return next((message for _, _, message in self._messages(topic)), None)

    def _choose(self, asked: list[str] | None) -> BagTopics:
        types = {c.topic: c.msgtype for c in self._reader.connections}
        images = sorted(t for t, m in types.items() if m in (IMAGE, COMPRESSED))
        if asked:
            unknown = [t for t in asked if t not in types]
            if unknown:
                raise InputFileError(f"the bag has no topic {', '.join(unknown)} (it has "
                                     f"{', '.join(sorted(types))})", file=self.path)
            images = [t for t in asked if types[t] in (IMAGE, COMPRESSED)]
        formats = {t: self._format(t) for t in images}
        depth = [t for t in images if formats[t] in DEPTH_TYPES]
        colour = [t for t in images if formats[t] not in DEPTH_TYPES and "compresseddepth" not in formats[t]]
        if not asked:  # a driver's usual extras: a raw topic's /compressed twin, infrared, raw depth
            colour = [t for t in colour if not (t.endswith("/compressed") and _base(t) in colour)]
            colour = [t for t in colour if formats[t] != "mono8"] or colour
            depth = [t for t in depth if "aligned" in t] or depth
        if not colour:
            raise InputFileError("the bag has no colour image topic (sensor_msgs/Image in "
                                 f"{', '.join(COLOUR_CHANNELS)} or CompressedImage)"
                                 + (" among --topics" if asked else ""), file=self.path)
        if len(colour) > 1:
            raise InputFileError(f"the bag has {len(colour)} colour image topics ({', '.join(colour)}); "
                                 "choose one camera with --topics", file=self.path)
        if len(depth) > 1:
            raise InputFileError(f"the bag has {len(depth)} depth image topics ({', '.join(depth)}); "
                                 "choose the one aligned to the colour with --topics", file=self.path)
        infos = [t for t in (asked or []) if types[t] == CAMERA_INFO]
        info = infos[0] if infos else posixpath.join(posixpath.dirname(_base(colour[0])), "camera_info")
        if types.get(info) != CAMERA_INFO:
            raise InputFileError(f"the bag has no camera_info for {colour[0]} (looked for {info}; "
                                 "name it with --topics)", file=self.path)
        return BagTopics(colour[0], depth[0] if depth else None, info)

    def _format(self, topic: str) -> str:
        """An Image's encoding as given, a CompressedImage's format in lower case."""
        message = self._first(topic)
        if message is None:
            return ""
        return message.encoding if hasattr(message, "encoding") else message.format.lower()

    def _camera(self, pose: Pose | None) -> Camera:
        info = self._first(self.topics.info)
        k = np.asarray(info.k, dtype=np.float64).reshape(3, 3)
        if info.width <= 0 or info.height <= 0 or k[0, 0] <= 0 or k[1, 1] <= 0:
            raise InputFileError(f"the camera_info on {self.topics.info} has no calibration "
                                 f"({info.width}x{info.height}, fx {k[0, 0]}, fy {k[1, 1]})", file=self.path)
        distortion = tuple(float(d) for d in info.d) or (0.0,) * 5
        if pose is None:
            pose = self._pose_from_tf(info.header.frame_id)
        return Camera(int(info.width), int(info.height), float(k[0, 0]), float(k[1, 1]), float(k[0, 2]),
                      float(k[1, 2]), distortion, tuple(float(c) for c in pose[0]),
                      tuple(float(c) for c in pose[1]))

    def _pose_from_tf(self, frame: str) -> Pose:
        """The optical frame's pose in the root of its /tf_static tree."""
        parents: dict[str, tuple[str, Pose]] = {}
        for _, _, message in self._messages(TF_STATIC):
            for t in message.transforms:
                move, turn = t.transform.translation, t.transform.rotation
                parents[t.child_frame_id.lstrip("/")] = (t.header.frame_id.lstrip("/"),
                                                         ((move.x, move.y, move.z),
                                                          (turn.x, turn.y, turn.z, turn.w)))
        frame = frame.lstrip("/")
        if frame not in parents:
            raise InputFileError(f"the bag's {TF_STATIC} has no transform to the camera's frame "
                                 f"{frame!r}; give the camera's pose with --camera", file=self.path)
        pose: Pose = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0))
        seen = set()
        while frame in parents and frame not in seen:
            seen.add(frame)
            frame, step = parents[frame]
            pose = chain(step, pose)
        return pose

    # --- frames ----------------------------------------------------------------------------------

    def frames(self) -> Iterator[Frame]:
        """Colour frames in time order (seconds from the first), each with its nearest depth."""
        pending: list[tuple[float, np.ndarray, str]] = []
        depths: list[tuple[float, np.ndarray]] = []  # the last depth before the pending colour, and after
        start = None
        count = 0
        for topic, timestamp, message in self._messages(self.topics.colour, self.topics.depth):
            stamp = _stamp(message, timestamp)
            start = stamp if start is None else start
            if topic == self.topics.colour:
                count += 1
                pending.append((stamp, self._colour(message, topic), f"{self.path}#{count}"))
            else:
                depths = [*depths[-1:], (stamp, self._depth(message))]
            while pending and (not self.topics.depth or (depths and depths[-1][0] >= pending[0][0])
                               or stamp - pending[0][0] > PENDING_SECONDS):
                yield self._frame(pending.pop(0), depths, start)
        for entry in pending:
            yield self._frame(entry, depths, start)
        if count == 0:
            raise InputFileError(f"the bag holds no messages on {self.topics.colour}", file=self.path)

    def _frame(self, entry, depths, start) -> Frame:
        stamp, image, source = entry
        nearest = min(depths, key=lambda d: abs(d[0] - stamp), default=None)
        depth = nearest[1] if nearest is not None and abs(nearest[0] - stamp) <= MAX_DEPTH_LAG else None
        return Frame(stamp - start, image, depth, source)

    def _size_check(self, width: int, height: int, topic: str) -> None:
        if (width, height) != (self.camera.width, self.camera.height):
            raise InputFileError(f"the image on {topic} is {width}x{height} pixels but its camera_info "
                                 f"({self.topics.info}) says {self.camera.width}x{self.camera.height}",
                                 file=self.path)

    def _colour(self, message, topic: str) -> np.ndarray:
        import cv2

        if hasattr(message, "format"):  # CompressedImage
            picture = cv2.imdecode(np.frombuffer(bytes(message.data), np.uint8), cv2.IMREAD_COLOR)
            if picture is None:
                raise InputFileError(f"a CompressedImage on {topic} (format {message.format!r}) cannot be "
                                     "decoded", file=self.path)
            self._size_check(picture.shape[1], picture.shape[0], topic)
            return cv2.cvtColor(picture, cv2.COLOR_BGR2RGB)
        channels = COLOUR_CHANNELS.get(message.encoding)
        if channels is None:
            raise InputFileError(f"the image on {topic} is encoded {message.encoding!r}; colour images "
                                 f"must be {', '.join(COLOUR_CHANNELS)}", file=self.path)
        pixels = _pixels(message, np.uint8, channels, topic, self.path)
        self._size_check(pixels.shape[1], pixels.shape[0], topic)
        if channels == 1:
            return np.repeat(pixels, 3, axis=2)
        if message.encoding.startswith("bgr"):
            pixels = pixels[:, :, 2::-1]
        return np.ascontiguousarray(pixels[:, :, :3])

    def _depth(self, message) -> np.ndarray:
        topic = self.topics.depth
        encoding = getattr(message, "encoding", "?")
        kind = DEPTH_TYPES.get(encoding)
        if kind is None:
            raise InputFileError(f"the depth image on {topic} is encoded {encoding!r}; depth must be "
                                 f"{' or '.join(DEPTH_TYPES)}", file=self.path)
        pixels = _pixels(message, kind, 1, topic, self.path)
        height, width = pixels.shape[:2]
        if (width, height) != (self.camera.width, self.camera.height):
            raise InputFileError(f"the depth image on {topic} is {width}x{height} pixels but the colour "
                                 f"camera is {self.camera.width}x{self.camera.height}; record depth aligned "
                                 "to the colour image", file=self.path)
        metres = pixels[:, :, 0].astype(np.float32)
        return metres * MILLIMETRE if kind is np.uint16 else metres


def _base(topic: str) -> str:
    """An image topic without its image_transport suffix (…/image_raw/compressed -> …/image_raw)."""
    return topic[: -len("/compressed")] if topic.endswith("/compressed") else topic


def _stamp(message, timestamp: int) -> float:
    """Seconds: the header's stamp (the exposure), or the bag's receive time when it is unset."""
    stamp = message.header.stamp
    return stamp.sec + stamp.nanosec * 1e-9 if (stamp.sec or stamp.nanosec) else timestamp * 1e-9


def _pixels(message, kind, channels: int, topic: str, path: Path) -> np.ndarray:
    """The message's rows (step bytes each, possibly padded) as height x width x channels, in
    its byte order."""
    dtype = np.dtype(kind).newbyteorder(">" if message.is_bigendian else "<")
    row = message.width * channels * dtype.itemsize
    data = np.frombuffer(bytes(message.data), np.uint8)
    if message.step < row or data.size < message.step * message.height:
        raise InputFileError(f"an image on {topic} holds {data.size} bytes, too few for "
                             f"{message.width}x{message.height} {message.encoding}", file=path)
    rows = data[: message.step * message.height].reshape(message.height, message.step)[:, :row]
    return np.ascontiguousarray(rows).view(dtype).reshape(message.height, message.width, channels)
