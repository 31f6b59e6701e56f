"""Every conversion between our types and ROS 2 messages, in one module (py_trees_ros style).

Messages are the classes the `rosbags` typestore builds from the real ROS 2 definitions
(`get_typestore(Stores.ROS2_HUMBLE)` by default; Jazzy has the same fields), so everything here
runs and is tested without a ROS installation. An rclpy node uses it through CDR bytes:
`to_cdr(msg)` gives what `Publisher.publish(bytes)` sends, and `from_cdr(data, msgtype)` reads
what a `raw=True` subscription receives.

Frames follow REP 103/105 (x forward, y left, z up; map → odom → base_link; camera optical
frames z forward, x right, y down). Times are float seconds on the backend's clock.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from functools import cache
from typing import Any

import numpy as np
from rosbags.interfaces import Nodetype
from rosbags.typesys import Stores, get_typestore

from mapping.geometry import GridGeometry, Odometry, Pose2D
from mapping.occupancy import OccupancyGrid, OccupancyParams
from mapping.semantic import room_label
from mapping.semantic_map import SemanticMap
from mapping.semantic_map_files import CATEGORY_COLOURS
from mission.backends.ros2.errors import ConversionError, EncodingError
from perception.categories import CATEGORIES, display_name
from perception.sensors import CameraIntrinsics, LaserScan

Msg = Any
"""A message object of a rosbags typestore (its class depends on the store)."""
Typestore = Any
"""A `rosbags.typesys` typestore."""

MAP_FRAME = "map"
ODOM_FRAME = "odom"
BASE_FRAME = "base_link"
CAMERA_FRAME = "camera_color_optical_frame"
LASER_FRAME = "base_scan"
"""REP 105 / common driver defaults for frame ids; every builder takes its frame as a parameter."""

IMAGE = "sensor_msgs/msg/Image"
CAMERA_INFO = "sensor_msgs/msg/CameraInfo"
LASER_SCAN = "sensor_msgs/msg/LaserScan"
ODOMETRY = "nav_msgs/msg/Odometry"
OCCUPANCY_GRID = "nav_msgs/msg/OccupancyGrid"
TF_MESSAGE = "tf2_msgs/msg/TFMessage"
TRANSFORM_STAMPED = "geometry_msgs/msg/TransformStamped"
MARKER = "visualization_msgs/msg/Marker"
MARKER_ARRAY = "visualization_msgs/msg/MarkerArray"
STRING = "std_msgs/msg/String"
BOOL = "std_msgs/msg/Bool"
TWIST = "geometry_msgs/msg/Twist"
TWIST_STAMPED = "geometry_msgs/msg/TwistStamped"
HEADER = "std_msgs/msg/Header"
TIME = "builtin_interfaces/msg/Time"

COLOUR_ENCODINGS = ("rgb8", "bgr8")
DEPTH_ENCODINGS = ("16UC1", "32FC1")
"""Image encodings read and written here (sensor_msgs/image_encodings spelling)."""

SEMANTIC_NS = "semantic_map/categories"
ROOM_LABEL_NS = "semantic_map/room_labels"
PLACES_NS = "semantic_map/places"
FRONTIER_NS = "frontiers"
FRONTIER_CELLS_NS = "frontiers/cells"
"""Marker namespaces: one CUBE_LIST per category (id = category index), one TEXT per room
(id = room id), one POINTS marker of the classified places, one POINTS marker of frontier
goals, one POINTS marker of every frontier cell."""

_BASE_DTYPES = {
    "bool": np.bool_,
    "byte": np.uint8,
    "char": np.uint8,
    "octet": np.uint8,
    "int8": np.int8,
    "uint8": np.uint8,
    "int16": np.int16,
    "uint16": np.uint16,
    "int32": np.int32,
    "uint32": np.uint32,
    "int64": np.int64,
    "uint64": np.uint64,
    "float32": np.float32,
    "float64": np.float64,
}


# --------------------------------------------------------------------------- typestore, CDR
@cache
def typestore_for(store: Stores = Stores.ROS2_HUMBLE) -> Typestore:
    """The (cached) rosbags typestore of a ROS 2 distribution; Humble unless told."""
    return get_typestore(store)


def _ts(typestore: Typestore | None) -> Typestore:
    return typestore_for() if typestore is None else typestore


def to_cdr(msg: Msg, msgtype: str, typestore: Typestore | None = None) -> bytes:
    """Serialise a message to little-endian CDR bytes (what rosbag2 stores and rclpy sends)."""
    return bytes(_ts(typestore).serialize_cdr(msg, msgtype))


def from_cdr(data: bytes | memoryview, msgtype: str, typestore: Typestore | None = None) -> Msg:
    """Deserialise CDR bytes of `msgtype`; raises ConversionError naming the type when the
    bytes do not hold such a message."""
    try:
        return _ts(typestore).deserialize_cdr(data, msgtype)
    except Exception as err:  # rosbags raises struct/index/key/typesys errors alike
        raise ConversionError(
            f"{len(data)} bytes are not a valid {msgtype} message ({type(err).__name__}: {err})"
        ) from err


def new_message(msgtype: str, typestore: Typestore | None = None, **fields: Any) -> Msg:
    """A `msgtype` message with the given fields and every other field zero, empty or default
    (recursively), so code does not depend on fields one distribution adds."""
    ts = _ts(typestore)
    if msgtype not in ts.fielddefs:
        raise ConversionError(f"message type {msgtype!r} is not in the typestore")
    _, fielddefs = ts.fielddefs[msgtype]
    names = {name for name, _ in fielddefs}
    unknown = sorted(set(fields) - names)
    if unknown:
        raise ConversionError(f"{msgtype} has no field(s) {unknown}")
    values = {
        name: fields[name] if name in fields else _zero(ts, kind, desc)
        for name, (kind, desc) in fielddefs
    }
    return ts.types[msgtype](**values)


def _zero(ts: Typestore, kind: Nodetype, desc: Any) -> Any:
    if kind == Nodetype.BASE:
        typ = desc[0]
        if typ == "string" or typ == "wstring":
            return ""
        if typ == "bool":
            return False
        return 0.0 if typ.startswith("float") else 0
    if kind == Nodetype.NAME:
        return new_message(desc, ts)
    (sub_kind, sub_desc), length = desc
    count = length if kind == Nodetype.ARRAY else 0
    if sub_kind == Nodetype.BASE and sub_desc[0] in _BASE_DTYPES:
        return np.zeros(count, dtype=_BASE_DTYPES[sub_desc[0]])
    return [_zero(ts, sub_kind, sub_desc) for _ in range(count)]


# --------------------------------------------------------------------------- time and header
def time_msg(stamp_s: float, typestore: Typestore | None = None) -> Msg:
    """builtin_interfaces/Time of a stamp [s] ≥ 0, rounded to the nanosecond."""
    sec, nanosec = divmod(stamp_ns(stamp_s), 1_000_000_000)
    if sec > 2**31 - 1:
        raise ConversionError(f"stamp {stamp_s} s does not fit builtin_interfaces/Time")
    return new_message(TIME, typestore, sec=int(sec), nanosec=int(nanosec))


def stamp_ns(stamp_s: float) -> int:
    """A stamp [s] as integer nanoseconds (rosbag2's timestamps); it must be finite and ≥ 0."""
    if not (math.isfinite(stamp_s) and stamp_s >= 0.0):
        raise ConversionError(f"stamp {stamp_s} s must be finite and >= 0")
    return round(stamp_s * 1e9)


def seconds_from_time(msg: Msg) -> float:
    """A builtin_interfaces/Time as float seconds."""
    if not 0 <= int(msg.nanosec) < 1_000_000_000:
        raise ConversionError(f"Time.nanosec {msg.nanosec} is not in [0, 1e9)")
    return int(msg.sec) + int(msg.nanosec) * 1e-9


def header_msg(frame_id: str, stamp_s: float, typestore: Typestore | None = None) -> Msg:
    """std_msgs/Header with a frame id and a stamp [s]."""
    return new_message(HEADER, typestore, stamp=time_msg(stamp_s, typestore), frame_id=frame_id)


# --------------------------------------------------------------------------- images
def _image_plane(msg: Msg, dtype: np.dtype[Any], channels: int) -> np.ndarray:
    """The (H, W, channels) pixels of an Image, honouring `step` and `is_bigendian`."""
    height, width, step = int(msg.height), int(msg.width), int(msg.step)
    pixel_bytes = dtype.itemsize * channels
    data = np.asarray(msg.data, dtype=np.uint8)
    if step < width * pixel_bytes:
        raise ConversionError(
            f"image step {step} B is shorter than a {msg.encoding} row of {width} px "
            f"({width * pixel_bytes} B)"
        )
    if data.size != step * height:
        raise ConversionError(
            f"{msg.encoding} image {width}x{height} with step {step} needs "
            f"{step * height} B of data, got {data.size}"
        )
    rows = data.reshape(height, step)[:, : width * pixel_bytes]
    stored = dtype.newbyteorder(">") if msg.is_bigendian else dtype.newbyteorder("<")
    typed = np.ascontiguousarray(rows).view(stored)
    return typed.reshape(height, width, channels).astype(dtype)


def rgb_from_image(msg: Msg) -> np.ndarray:
    """sensor_msgs/Image (rgb8 or bgr8) → (H, W, 3) uint8 in RGB order."""
    if msg.encoding not in COLOUR_ENCODINGS:
        raise EncodingError(
            f"colour image encoding {msg.encoding!r} is not one of {', '.join(COLOUR_ENCODINGS)}"
        )
    pixels = _image_plane(msg, np.dtype(np.uint8), 3)
    return pixels if msg.encoding == "rgb8" else np.ascontiguousarray(pixels[..., ::-1])


def depth_from_image(msg: Msg) -> np.ndarray:
    """sensor_msgs/Image depth → (H, W) float32 [m] along the optical axis, 0 where invalid.

    16UC1 holds millimetres (0 = invalid); 32FC1 holds metres, where NaN and ±inf (REP 118's
    invalid, too-far and too-near) all become 0.
    """
    if msg.encoding == "16UC1":
        mm = _image_plane(msg, np.dtype(np.uint16), 1)[..., 0]
        # Division is correctly rounded: 1234 mm becomes the float32 nearest to 1.234 m.
        return mm.astype(np.float32) / np.float32(1000.0)
    if msg.encoding == "32FC1":
        metres = _image_plane(msg, np.dtype(np.float32), 1)[..., 0]
        return np.where(np.isfinite(metres), metres, np.float32(0.0)).astype(np.float32)
    raise EncodingError(
        f"depth image encoding {msg.encoding!r} is not one of {', '.join(DEPTH_ENCODINGS)}"
    )


def image_from_rgb(
    rgb: np.ndarray,
    frame_id: str,
    stamp_s: float,
    encoding: str = "rgb8",
    typestore: Typestore | None = None,
) -> Msg:
    """(H, W, 3) uint8 RGB → sensor_msgs/Image in `encoding` (rgb8 or bgr8), little-endian."""
    if rgb.dtype != np.uint8 or rgb.ndim != 3 or rgb.shape[2] != 3:
        raise ConversionError(f"rgb must be uint8 (H, W, 3), got {rgb.dtype} {rgb.shape}")
    if encoding not in COLOUR_ENCODINGS:
        raise EncodingError(f"colour encoding {encoding!r} is not one of {COLOUR_ENCODINGS}")
    pixels = rgb if encoding == "rgb8" else rgb[..., ::-1]
    return _image(np.ascontiguousarray(pixels), 3, encoding, frame_id, stamp_s, typestore)


def image_from_depth(
    depth_m: np.ndarray,
    frame_id: str,
    stamp_s: float,
    encoding: str = "16UC1",
    typestore: Typestore | None = None,
) -> Msg:
    """(H, W) float32 depth [m], 0 = invalid → sensor_msgs/Image.

    16UC1: rounded to whole millimetres (a depth above 65.535 m is an error); 32FC1: metres,
    with invalid pixels written as NaN (REP 118).
    """
    if depth_m.dtype != np.float32 or depth_m.ndim != 2:
        raise ConversionError(f"depth must be float32 (H, W), got {depth_m.dtype} {depth_m.shape}")
    bad = ~np.isfinite(depth_m) | (depth_m < 0.0)
    if bad.any():
        raise ConversionError(
            f"depth has {int(bad.sum())} NaN, infinite or negative pixels "
            f"(first {float(depth_m[bad][0])}); 0 marks invalid"
        )
    if encoding == "16UC1":
        mm = np.rint(depth_m.astype(np.float64) * 1000.0)
        if mm.max(initial=0.0) > np.iinfo(np.uint16).max:
            raise ConversionError(
                f"depth {float(depth_m.max())} m exceeds 16UC1's 65.535 m in millimetres"
            )
        plane = mm.astype("<u2")
    elif encoding == "32FC1":
        plane = np.where(depth_m > 0.0, depth_m, np.float32(np.nan)).astype("<f4")
    else:
        raise EncodingError(f"depth encoding {encoding!r} is not one of {DEPTH_ENCODINGS}")
    return _image(plane[..., None], 1, encoding, frame_id, stamp_s, typestore)


def _image(
    pixels: np.ndarray,
    channels: int,
    encoding: str,
    frame_id: str,
    stamp_s: float,
    typestore: Typestore | None,
) -> Msg:
    height, width = pixels.shape[:2]
    data = np.frombuffer(np.ascontiguousarray(pixels).tobytes(), dtype=np.uint8)
    return new_message(
        IMAGE,
        typestore,
        header=header_msg(frame_id, stamp_s, typestore),
        height=height,
        width=width,
        encoding=encoding,
        is_bigendian=0,
        step=width * channels * pixels.dtype.itemsize,
        data=data,
    )


# --------------------------------------------------------------------------- camera info
def camera_info_from_intrinsics(
    intrinsics: CameraIntrinsics,
    frame_id: str,
    stamp_s: float,
    typestore: Typestore | None = None,
) -> Msg:
    """CameraIntrinsics → sensor_msgs/CameraInfo: plumb_bob with zero distortion, R = I,
    P = [K | 0] (a rectified monocular camera)."""
    k = intrinsics.matrix().ravel()
    p = np.hstack([intrinsics.matrix(), np.zeros((3, 1))]).ravel()
    return new_message(
        CAMERA_INFO,
        typestore,
        header=header_msg(frame_id, stamp_s, typestore),
        height=intrinsics.height,
        width=intrinsics.width,
        distortion_model="plumb_bob",
        d=np.zeros(5, dtype=np.float64),
        k=k.astype(np.float64),
        r=np.eye(3).ravel(),
        p=p.astype(np.float64),
    )


def intrinsics_from_camera_info(msg: Msg, *, ignore_distortion: bool = False) -> CameraIntrinsics:
    """sensor_msgs/CameraInfo → CameraIntrinsics from K and the image size.

    Our pinhole model has no distortion or skew: non-zero D raises ConversionError unless
    `ignore_distortion` (then D is dropped knowingly), non-zero skew always raises.
    """
    k = np.asarray(msg.k, dtype=np.float64)
    if k.shape != (9,) or not np.all(np.isfinite(k)) or k[0] <= 0.0 or k[4] <= 0.0:
        raise ConversionError(f"camera_info K {k.tolist()} is not a valid camera matrix")
    if k[1] != 0.0:
        raise ConversionError(f"camera_info K has skew {k[1]}; only zero skew is supported")
    d = np.asarray(msg.d, dtype=np.float64)
    if np.any(d != 0.0) and not ignore_distortion:
        raise ConversionError(
            f"camera_info has {msg.distortion_model!r} distortion {d.tolist()}; "
            "undistort first or pass ignore_distortion=True"
        )
    if int(msg.width) <= 0 or int(msg.height) <= 0:
        raise ConversionError(f"camera_info size {msg.width}x{msg.height} must be positive")
    return CameraIntrinsics(
        float(k[0]), float(k[4]), float(k[2]), float(k[5]), int(msg.width), int(msg.height)
    )


# --------------------------------------------------------------------------- poses, TF, odometry
def quaternion_from_yaw(yaw_rad: float, typestore: Typestore | None = None) -> Msg:
    """geometry_msgs/Quaternion of a rotation by `yaw_rad` about +z."""
    half = 0.5 * yaw_rad
    return new_message(
        "geometry_msgs/msg/Quaternion",
        typestore,
        x=0.0,
        y=0.0,
        z=math.sin(half),
        w=math.cos(half),
    )


def yaw_from_quaternion(q: Msg) -> float:
    """Yaw [rad] in [-π, π) of a geometry_msgs/Quaternion (normalised first).

    For a tilted rotation this is the Z of its Z-Y-X (yaw-pitch-roll) Euler angles, the
    heading of its x axis projected on the ground plane, as tf2's getYaw gives; roll and pitch
    are dropped, the planar robot's choice.
    """
    x, y, z, w = float(q.x), float(q.y), float(q.z), float(q.w)
    norm = math.sqrt(x * x + y * y + z * z + w * w)
    if not (math.isfinite(norm) and norm > 1e-9):
        raise ConversionError(f"quaternion ({x}, {y}, {z}, {w}) has no direction")
    x, y, z, w = x / norm, y / norm, z / norm, w / norm
    yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return (yaw + math.pi) % (2.0 * math.pi) - math.pi


def _pose_msg(pose: Pose2D, typestore: Typestore | None) -> Msg:
    position = new_message("geometry_msgs/msg/Point", typestore, x=pose.x_m, y=pose.y_m, z=0.0)
    return new_message(
        "geometry_msgs/msg/Pose",
        typestore,
        position=position,
        orientation=quaternion_from_yaw(pose.yaw_rad, typestore),
    )


def _pose2d(position: Msg, orientation: Msg, what: str) -> Pose2D:
    x, y = float(position.x), float(position.y)
    if not (math.isfinite(x) and math.isfinite(y)):
        raise ConversionError(f"{what} position ({x}, {y}) is not finite")
    return Pose2D(x, y, yaw_from_quaternion(orientation))


@dataclass(frozen=True)
class Transform2D:
    """A planar transform `parent_frame` → `child_frame` at `stamp_s` [s]: the child's pose in
    the parent frame. Heights and tilts are dropped on reading (see yaw_from_quaternion)."""

    parent_frame: str
    child_frame: str
    pose: Pose2D
    stamp_s: float


def transform_msg(transform: Transform2D, typestore: Typestore | None = None) -> Msg:
    """Transform2D → geometry_msgs/TransformStamped (z = 0)."""
    translation = new_message(
        "geometry_msgs/msg/Vector3",
        typestore,
        x=transform.pose.x_m,
        y=transform.pose.y_m,
        z=0.0,
    )
    inner = new_message(
        "geometry_msgs/msg/Transform",
        typestore,
        translation=translation,
        rotation=quaternion_from_yaw(transform.pose.yaw_rad, typestore),
    )
    return new_message(
        TRANSFORM_STAMPED,
        typestore,
        header=header_msg(transform.parent_frame, transform.stamp_s, typestore),
        child_frame_id=transform.child_frame,
        transform=inner,
    )


def transform_from_msg(msg: Msg) -> Transform2D:
    """geometry_msgs/TransformStamped → Transform2D (planar)."""
    what = f"transform {msg.header.frame_id} -> {msg.child_frame_id}"
    pose = _pose2d(msg.transform.translation, msg.transform.rotation, what)
    return Transform2D(
        msg.header.frame_id, msg.child_frame_id, pose, seconds_from_time(msg.header.stamp)
    )


def tf_message(transforms: Sequence[Transform2D], typestore: Typestore | None = None) -> Msg:
    """tf2_msgs/TFMessage of one or more planar transforms."""
    return new_message(
        TF_MESSAGE, typestore, transforms=[transform_msg(t, typestore) for t in transforms]
    )


def transforms_from_tf(msg: Msg) -> list[Transform2D]:
    """tf2_msgs/TFMessage → its transforms, in message order."""
    return [transform_from_msg(t) for t in msg.transforms]


def static_transform_msg(
    parent_frame: str,
    child_frame: str,
    translation_m: np.ndarray,
    rotation: np.ndarray,
    stamp_s: float,
    typestore: Typestore | None = None,
) -> Msg:
    """A 3D geometry_msgs/TransformStamped (for /tf_static): the child frame's origin
    `translation_m` (3,) [m] and its axes `rotation` (3, 3) (child vectors → parent) in the
    parent frame. Raises ConversionError for a non-finite translation or a matrix that is
    not a rotation."""
    t = np.asarray(translation_m, dtype=np.float64)
    if t.shape != (3,) or not np.all(np.isfinite(t)):
        raise ConversionError(f"translation {t.tolist()} must be 3 finite numbers [m]")
    x, y, z, w = quaternion_from_rotation(rotation)
    inner = new_message(
        "geometry_msgs/msg/Transform",
        typestore,
        translation=new_message(
            "geometry_msgs/msg/Vector3", typestore, x=float(t[0]), y=float(t[1]), z=float(t[2])
        ),
        rotation=new_message("geometry_msgs/msg/Quaternion", typestore, x=x, y=y, z=z, w=w),
    )
    return new_message(
        TRANSFORM_STAMPED,
        typestore,
        header=header_msg(parent_frame, stamp_s, typestore),
        child_frame_id=child_frame,
        transform=inner,
    )


def quaternion_from_rotation(rotation: np.ndarray) -> tuple[float, float, float, float]:
    """(x, y, z, w) with w ≥ 0 of a (3, 3) rotation matrix; ConversionError if it is not one."""
    r = np.asarray(rotation, dtype=np.float64)
    if (
        r.shape != (3, 3)
        or not np.all(np.isfinite(r))
        or not np.allclose(r @ r.T, np.eye(3), atol=1e-9)
        or np.linalg.det(r) < 0.0
    ):
        raise ConversionError(f"matrix {r.tolist()} is not a rotation")
    # Shepperd's method: take the largest of the four squared components for stability.
    trace = float(np.trace(r))
    squares = [1.0 + 2.0 * r[0, 0] - trace, 1.0 + 2.0 * r[1, 1] - trace]
    squares += [1.0 + 2.0 * r[2, 2] - trace, 1.0 + trace]
    k = int(np.argmax(squares))
    big = 0.5 * math.sqrt(squares[k])
    f = 0.25 / big
    if k == 0:
        q = (big, f * (r[0, 1] + r[1, 0]), f * (r[0, 2] + r[2, 0]), f * (r[2, 1] - r[1, 2]))
    elif k == 1:
        q = (f * (r[0, 1] + r[1, 0]), big, f * (r[1, 2] + r[2, 1]), f * (r[0, 2] - r[2, 0]))
    elif k == 2:
        q = (f * (r[0, 2] + r[2, 0]), f * (r[1, 2] + r[2, 1]), big, f * (r[1, 0] - r[0, 1]))
    else:
        q = (f * (r[2, 1] - r[1, 2]), f * (r[0, 2] - r[2, 0]), f * (r[1, 0] - r[0, 1]), big)
    sign = -1.0 if q[3] < 0.0 else 1.0
    return (sign * q[0], sign * q[1], sign * q[2], sign * q[3])


def rotation_from_quaternion(q: Msg) -> np.ndarray:
    """(3, 3) rotation matrix of a geometry_msgs/Quaternion (normalised first)."""
    x, y, z, w = float(q.x), float(q.y), float(q.z), float(q.w)
    norm = math.sqrt(x * x + y * y + z * z + w * w)
    if not (math.isfinite(norm) and norm > 1e-9):
        raise ConversionError(f"quaternion ({x}, {y}, {z}, {w}) has no direction")
    x, y, z, w = x / norm, y / norm, z / norm, w / norm
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


# --------------------------------------------------------------------------- velocity, bool
def twist_msg(linear_mps: float, angular_radps: float, typestore: Typestore | None = None) -> Msg:
    """geometry_msgs/Twist of a planar command: linear.x [m/s], angular.z [rad/s]; raises
    ConversionError when either is not finite."""
    if not (math.isfinite(linear_mps) and math.isfinite(angular_radps)):
        raise ConversionError(f"velocity command ({linear_mps}, {angular_radps}) is not finite")
    return new_message(
        TWIST,
        typestore,
        linear=new_message("geometry_msgs/msg/Vector3", typestore, x=float(linear_mps)),
        angular=new_message("geometry_msgs/msg/Vector3", typestore, z=float(angular_radps)),
    )


def twist_stamped_msg(
    linear_mps: float,
    angular_radps: float,
    frame_id: str,
    stamp_s: float,
    typestore: Typestore | None = None,
) -> Msg:
    """geometry_msgs/TwistStamped (Jazzy's Nav2 cmd_vel) of a planar command in `frame_id`."""
    return new_message(
        TWIST_STAMPED,
        typestore,
        header=header_msg(frame_id, stamp_s, typestore),
        twist=twist_msg(linear_mps, angular_radps, typestore),
    )


def velocity_from_twist(msg: Msg) -> tuple[float, float]:
    """(linear.x [m/s], angular.z [rad/s]) of a Twist or a TwistStamped."""
    twist = msg.twist if hasattr(msg, "twist") else msg
    return float(twist.linear.x), float(twist.angular.z)


def bool_msg(value: bool, typestore: Typestore | None = None) -> Msg:
    """std_msgs/Bool (a bumper's contact)."""
    return new_message(BOOL, typestore, data=bool(value))


def bool_from_msg(msg: Msg) -> bool:
    """std_msgs/Bool → bool."""
    return bool(msg.data)


def odometry_msg(
    odometry: Odometry,
    odom_frame: str = ODOM_FRAME,
    base_frame: str = BASE_FRAME,
    typestore: Typestore | None = None,
) -> Msg:
    """mapping.geometry.Odometry → nav_msgs/Odometry: pose in `odom_frame`, twist (linear.x,
    angular.z) in `base_frame`; covariances zero (unknown)."""
    pose = new_message(
        "geometry_msgs/msg/PoseWithCovariance",
        typestore,
        pose=_pose_msg(odometry.pose_odom, typestore),
    )
    twist = new_message(
        "geometry_msgs/msg/Twist",
        typestore,
        linear=new_message("geometry_msgs/msg/Vector3", typestore, x=odometry.linear_mps),
        angular=new_message("geometry_msgs/msg/Vector3", typestore, z=odometry.angular_radps),
    )
    return new_message(
        ODOMETRY,
        typestore,
        header=header_msg(odom_frame, odometry.stamp_s, typestore),
        child_frame_id=base_frame,
        pose=pose,
        twist=new_message("geometry_msgs/msg/TwistWithCovariance", typestore, twist=twist),
    )


def odometry_from_msg(msg: Msg) -> Odometry:
    """nav_msgs/Odometry → mapping.geometry.Odometry (planar: x, y, yaw, v_x, ω_z)."""
    pose = _pose2d(msg.pose.pose.position, msg.pose.pose.orientation, "odometry")
    linear, angular = float(msg.twist.twist.linear.x), float(msg.twist.twist.angular.z)
    if not (math.isfinite(linear) and math.isfinite(angular)):
        raise ConversionError(f"odometry twist ({linear}, {angular}) is not finite")
    return Odometry(pose, linear, angular, seconds_from_time(msg.header.stamp))


# --------------------------------------------------------------------------- laser scans
def laser_scan_msg(
    scan: LaserScan, frame_id: str = LASER_FRAME, typestore: Typestore | None = None
) -> Msg:
    """perception LaserScan → sensor_msgs/LaserScan (angles and ranges become float32)."""
    return new_message(
        LASER_SCAN,
        typestore,
        header=header_msg(frame_id, scan.stamp_s, typestore),
        angle_min=scan.angle_min,
        angle_max=scan.angle_max,
        angle_increment=scan.angle_increment,
        range_min=scan.range_min,
        range_max=scan.range_max,
        ranges=np.asarray(scan.ranges, dtype=np.float32),
        intensities=np.zeros(0, dtype=np.float32),
    )


def laser_scan_from_msg(msg: Msg) -> LaserScan:
    """sensor_msgs/LaserScan → perception LaserScan (ranges (N,) float32 [m])."""
    try:
        return LaserScan(
            float(msg.angle_min),
            float(msg.angle_max),
            float(msg.angle_increment),
            float(msg.range_min),
            float(msg.range_max),
            np.asarray(msg.ranges, dtype=np.float32).copy(),
            seconds_from_time(msg.header.stamp),
        )
    except ValueError as err:
        raise ConversionError(f"laser scan in {msg.header.frame_id!r}: {err}") from err


# --------------------------------------------------------------------------- occupancy grids
def _resolution_from_float32(value: float) -> float:
    """The shortest decimal that rounds to the float32 `value`: 0.05 comes back as 0.05."""
    return float(str(np.float32(value)))


def occupancy_grid_msg(
    grid: OccupancyGrid,
    stamp_s: float,
    frame_id: str = MAP_FRAME,
    typestore: Typestore | None = None,
) -> Msg:
    """OccupancyGrid → nav_msgs/OccupancyGrid: `grid.to_ros()` row-major with row 0 at the
    smallest y, origin = the outer corner of cell (0, 0), no rotation."""
    g = grid.geometry
    info = new_message(
        "nav_msgs/msg/MapMetaData",
        typestore,
        map_load_time=time_msg(stamp_s, typestore),
        resolution=g.resolution_m,
        width=g.width,
        height=g.height,
        origin=_pose_msg(Pose2D(g.origin_x_m, g.origin_y_m, 0.0), typestore),
    )
    return new_message(
        OCCUPANCY_GRID,
        typestore,
        header=header_msg(frame_id, stamp_s, typestore),
        info=info,
        data=np.ascontiguousarray(grid.to_ros()).ravel(),
    )


def occupancy_values_from_msg(msg: Msg) -> tuple[GridGeometry, np.ndarray]:
    """nav_msgs/OccupancyGrid → (geometry, (H, W) int8 values −1 or 0..100, row 0 at the
    smallest y). The resolution is read back as the shortest decimal of its float32."""
    info = msg.info
    width, height = int(info.width), int(info.height)
    data = np.asarray(msg.data, dtype=np.int8)
    if data.size != width * height:
        raise ConversionError(
            f"occupancy grid {width}x{height} needs {width * height} cells, got {data.size}"
        )
    yaw = yaw_from_quaternion(info.origin.orientation)
    if abs(yaw) > 1e-9:
        raise ConversionError(f"occupancy grid origin is rotated by {yaw} rad; only 0 is supported")
    bad = (data < -1) | (data > 100)
    if bad.any():
        raise ConversionError(f"occupancy value {int(data[bad][0])} is not -1 or 0..100")
    geometry = GridGeometry(
        _resolution_from_float32(float(info.resolution)),
        float(info.origin.position.x),
        float(info.origin.position.y),
        width,
        height,
    )
    return geometry, data.reshape(height, width).copy()


def occupancy_grid_from_msg(msg: Msg, params: OccupancyParams | None = None) -> OccupancyGrid:
    """nav_msgs/OccupancyGrid → a fixed OccupancyGrid whose log-odds are logit(value / 100)
    (clamped by `params`), 0 for −1. Its `to_ros()` gives the message's values back for every
    value within the clamping bounds (12..97 with the defaults; 0 and 100 from a SLAM map
    come back as 12 and 97, still free and occupied)."""
    geometry, values = occupancy_values_from_msg(msg)
    p = params or OccupancyParams()
    prob = np.clip(values.astype(np.float64) / 100.0, 1e-6, 1.0 - 1e-6)
    log_odds = np.where(values < 0, 0.0, np.log(prob / (1.0 - prob)))
    log_odds = np.clip(log_odds, p.log_odds_min, p.log_odds_max).astype(np.float32)
    return OccupancyGrid(geometry, log_odds, params=p, grows=False)


# --------------------------------------------------------------------------- markers
def _colour(rgb: tuple[int, int, int], alpha: float, typestore: Typestore | None) -> Msg:
    return new_message(
        "std_msgs/msg/ColorRGBA",
        typestore,
        r=rgb[0] / 255.0,
        g=rgb[1] / 255.0,
        b=rgb[2] / 255.0,
        a=alpha,
    )


def _points(xy: np.ndarray, z_m: float, typestore: Typestore | None) -> list[Msg]:
    # The class itself, not new_message: markers hold tens of thousands of points.
    point = _ts(typestore).types["geometry_msgs/msg/Point"]
    z = float(z_m)
    return [point(x=x, y=y, z=z) for x, y in np.asarray(xy, dtype=np.float64).tolist()]


def _marker(
    ns: str,
    marker_id: int,
    marker_type: str,
    frame_id: str,
    stamp_s: float,
    typestore: Typestore | None,
    position_m: tuple[float, float, float] = (0.0, 0.0, 0.0),
    **fields: Any,
) -> Msg:
    ts = _ts(typestore)
    cls = ts.types[MARKER]
    identity = new_message("geometry_msgs/msg/Quaternion", ts, w=1.0)
    x, y, z = position_m
    point = new_message("geometry_msgs/msg/Point", ts, x=x, y=y, z=z)
    return new_message(
        MARKER,
        ts,
        header=header_msg(frame_id, stamp_s, ts),
        ns=ns,
        id=marker_id,
        type=getattr(cls, marker_type),
        action=fields.pop("action", cls.ADD),
        pose=new_message("geometry_msgs/msg/Pose", ts, position=point, orientation=identity),
        **fields,
    )


def semantic_map_markers(
    semantic: SemanticMap,
    stamp_s: float,
    frame_id: str = MAP_FRAME,
    alpha: float = 0.5,
    typestore: Typestore | None = None,
) -> Msg:
    """SemanticMap → visualization_msgs/MarkerArray for RViz/Foxglove.

    Per category k (ns SEMANTIC_NS, id k): a CUBE_LIST of the centres of the cells painted k,
    each cube one cell wide and 2 cm high, in the category's colour of the semantic map PNG
    (a DELETE marker when no cell has that category, so a stale one disappears). Per room with
    a belief (ns ROOM_LABEL_NS, id = room id): a TEXT_VIEW_FACING label "office 0.87" 0.5 m
    above the room's centroid. One POINTS marker (ns PLACES_NS, id 0) of the classified
    places, each coloured by its own label.
    """
    ts = _ts(typestore)
    cls = ts.types[MARKER]
    g = semantic.geometry
    res = g.resolution_m
    markers: list[Msg] = []
    for k, name in enumerate(CATEGORIES):
        rows, cols = np.nonzero(semantic.categories == k)
        if rows.size == 0:
            markers.append(
                _marker(SEMANTIC_NS, k, "CUBE_LIST", frame_id, stamp_s, ts, action=cls.DELETE)
            )
            continue
        centres = g.cell_to_world(rows, cols)
        markers.append(
            _marker(
                SEMANTIC_NS,
                k,
                "CUBE_LIST",
                frame_id,
                stamp_s,
                ts,
                scale=new_message("geometry_msgs/msg/Vector3", ts, x=res, y=res, z=0.02),
                color=_colour(CATEGORY_COLOURS[name], alpha, ts),
                points=_points(centres, 0.0, ts),
                text=name,
            )
        )
    for rid, belief in sorted(semantic.beliefs.items()):
        rows, cols = np.nonzero(semantic.rooms == rid)
        if rows.size == 0:
            continue
        cx, cy = g.cell_to_world(rows, cols).mean(axis=0)
        label = room_label(belief)
        text = f"{display_name(label)} {belief.distribution[CATEGORIES.index(label)]:.2f}"
        markers.append(
            _marker(
                ROOM_LABEL_NS,
                rid,
                "TEXT_VIEW_FACING",
                frame_id,
                stamp_s,
                ts,
                position_m=(float(cx), float(cy), 0.5),
                scale=new_message("geometry_msgs/msg/Vector3", ts, z=0.4),
                color=_colour((255, 255, 255), 1.0, ts),
                text=text,
            )
        )
    places = semantic.observations
    if places:
        xy = np.array([[o.pose.x_m, o.pose.y_m] for o in places], dtype=np.float64)
        markers.append(
            _marker(
                PLACES_NS,
                0,
                "POINTS",
                frame_id,
                stamp_s,
                ts,
                scale=new_message("geometry_msgs/msg/Vector3", ts, x=0.2, y=0.2),
                color=_colour((255, 255, 255), 1.0, ts),
                points=_points(xy, 0.1, ts),
                colors=[_colour(CATEGORY_COLOURS[o.label], 1.0, ts) for o in places],
            )
        )
    return new_message(MARKER_ARRAY, ts, markers=markers)


def categories_from_markers(msg: Msg, geometry: GridGeometry) -> np.ndarray:
    """The (H, W) int16 category raster (−1 = none) that semantic_map_markers drew on
    `geometry`, read back from the CUBE_LIST markers of SEMANTIC_NS."""
    out = np.full(geometry.shape, -1, dtype=np.int16)
    for marker in msg.markers:
        if marker.ns != SEMANTIC_NS or marker.action != type(marker).ADD:
            continue
        if not 0 <= int(marker.id) < len(CATEGORIES):
            raise ConversionError(f"semantic marker id {marker.id} is not a category index")
        xy = np.array([[p.x, p.y] for p in marker.points], dtype=np.float64).reshape(-1, 2)
        cells = geometry.world_to_cell(xy[:, 0], xy[:, 1])
        inside = geometry.contains(cells[:, 0], cells[:, 1])
        if not np.all(inside):
            raise ConversionError(
                f"semantic marker {marker.id} has {int((~inside).sum())} points outside the grid"
            )
        out[cells[:, 0], cells[:, 1]] = int(marker.id)
    return out


def room_labels_from_markers(msg: Msg) -> dict[int, str]:
    """Room id → label text of the TEXT_VIEW_FACING markers of ROOM_LABEL_NS."""
    return {int(m.id): str(m.text) for m in msg.markers if m.ns == ROOM_LABEL_NS}


def _xy(points_xy_m: Iterable[tuple[float, float]] | np.ndarray, what: str) -> np.ndarray:
    xy = np.asarray(list(points_xy_m) if not isinstance(points_xy_m, np.ndarray) else points_xy_m)
    xy = xy.astype(np.float64).reshape(-1, 2)
    if not np.all(np.isfinite(xy)):
        raise ConversionError(f"{what} contain non-finite values: {xy.tolist()[:4]}")
    return xy


def _points_marker(
    ns: str,
    xy: np.ndarray,
    size_m: float,
    rgb: tuple[int, int, int],
    frame_id: str,
    stamp_s: float,
    ts: Typestore,
) -> Msg:
    if xy.shape[0] == 0:
        return _marker(ns, 0, "POINTS", frame_id, stamp_s, ts, action=ts.types[MARKER].DELETE)
    return _marker(
        ns,
        0,
        "POINTS",
        frame_id,
        stamp_s,
        ts,
        scale=new_message("geometry_msgs/msg/Vector3", ts, x=size_m, y=size_m),
        color=_colour(rgb, 1.0, ts),
        points=_points(xy, 0.05, ts),
    )


def frontier_markers(
    points_xy_m: Iterable[tuple[float, float]] | np.ndarray,
    stamp_s: float,
    frame_id: str = MAP_FRAME,
    typestore: Typestore | None = None,
    cells_xy_m: np.ndarray | None = None,
) -> Msg:
    """Frontier goals (x, y) [m, map frame] → MarkerArray with one POINTS marker (ns
    FRONTIER_NS, id 0), 0.15 m magenta points; with `cells_xy_m` (N, 2) [m] (every frontier
    cell's centre) a second POINTS marker (ns FRONTIER_CELLS_NS, id 0), 0.05 m cyan points.
    An empty set of points gives a DELETE marker, so a stale one disappears."""
    ts = _ts(typestore)
    goals = _xy(points_xy_m, "frontier points")
    markers = [_points_marker(FRONTIER_NS, goals, 0.15, (255, 0, 255), frame_id, stamp_s, ts)]
    if cells_xy_m is not None:
        cells = _xy(cells_xy_m, "frontier cells")
        markers.append(
            _points_marker(FRONTIER_CELLS_NS, cells, 0.05, (0, 255, 255), frame_id, stamp_s, ts)
        )
    return new_message(MARKER_ARRAY, ts, markers=markers)


def frontiers_from_markers(msg: Msg, ns: str = FRONTIER_NS) -> np.ndarray:
    """(N, 2) float64 points [m] of the `ns` markers (goals; FRONTIER_CELLS_NS for the
    cells); N may be 0."""
    pts = [
        (float(p.x), float(p.y))
        for m in msg.markers
        if m.ns == ns and m.action == type(m).ADD
        for p in m.points
    ]
    return np.array(pts, dtype=np.float64).reshape(-1, 2)


# --------------------------------------------------------------------------- JSON strings
def json_string_msg(payload: dict[str, Any], typestore: Typestore | None = None) -> Msg:
    """A JSON object → std_msgs/String (compact, NaN and inf refused as not JSON)."""
    if not isinstance(payload, dict):
        raise ConversionError(f"JSON payload must be a dict, got {type(payload).__name__}")
    try:
        text = json.dumps(payload, allow_nan=False, separators=(",", ":"))
    except (TypeError, ValueError) as err:
        raise ConversionError(f"payload is not JSON-serialisable: {err}") from err
    return new_message(STRING, typestore, data=text)


def json_from_string_msg(msg: Msg) -> dict[str, Any]:
    """std_msgs/String holding a JSON object → the dict."""
    try:
        value = json.loads(msg.data)
    except json.JSONDecodeError as err:
        raise ConversionError(f"string {msg.data[:60]!r} is not JSON: {err}") from err
    if not isinstance(value, dict):
        raise ConversionError(f"JSON payload {msg.data[:60]!r} is not an object")
    return value
