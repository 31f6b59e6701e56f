"""Round trips of every message type through CDR with the Humble and Jazzy definitions."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from rosbags.typesys import Stores

from mapping.geometry import GridGeometry, Odometry, Pose2D
from mapping.occupancy import OccupancyGrid
from mapping.semantic import PlaceObservation, RoomBelief
from mapping.semantic_map import SemanticMap
from mapping.semantic_map_files import CATEGORY_COLOURS
from mission.backends.ros2 import conversions as conv
from mission.backends.ros2.errors import ConversionError, EncodingError
from perception.categories import CATEGORIES
from perception.sensors import CameraIntrinsics, LaserScan

USED_TYPES = (
    conv.IMAGE,
    conv.CAMERA_INFO,
    conv.LASER_SCAN,
    conv.ODOMETRY,
    conv.OCCUPANCY_GRID,
    conv.TF_MESSAGE,
    conv.TRANSFORM_STAMPED,
    conv.MARKER,
    conv.MARKER_ARRAY,
    conv.STRING,
    conv.HEADER,
    conv.TIME,
    conv.TWIST,
    conv.TWIST_STAMPED,
    conv.BOOL,
)


@pytest.fixture(params=[Stores.ROS2_HUMBLE, Stores.ROS2_JAZZY], ids=["humble", "jazzy"])
def ts(request: pytest.FixtureRequest) -> conv.Typestore:
    return conv.typestore_for(request.param)


def through_cdr(msg: conv.Msg, msgtype: str, ts: conv.Typestore) -> conv.Msg:
    return conv.from_cdr(conv.to_cdr(msg, msgtype, ts), msgtype, ts)


def test_humble_and_jazzy_define_the_used_types_alike() -> None:
    humble = conv.typestore_for(Stores.ROS2_HUMBLE)
    jazzy = conv.typestore_for(Stores.ROS2_JAZZY)
    for msgtype in USED_TYPES:
        assert humble.fielddefs[msgtype][1] == jazzy.fielddefs[msgtype][1], msgtype
    # Constants too, except that Jazzy's Marker adds ARROW_STRIP (not used here).
    extra = set(jazzy.fielddefs[conv.MARKER][0]) - set(humble.fielddefs[conv.MARKER][0])
    assert {name for name, _, _ in extra} == {"ARROW_STRIP"}


# ----------------------------------------------------------------------------- time, header
@given(st.floats(min_value=0.0, max_value=1e6, allow_nan=False))
def test_time_round_trip_is_within_a_nanosecond(stamp_s: float) -> None:
    msg = conv.time_msg(stamp_s)
    assert 0 <= msg.nanosec < 1_000_000_000
    assert abs(conv.seconds_from_time(msg) - stamp_s) <= 0.5e-9 + 4 * math.ulp(stamp_s)


def test_header_carries_frame_and_stamp(ts: conv.Typestore) -> None:
    back = through_cdr(conv.header_msg("map", 12.25, ts), conv.HEADER, ts)
    assert back.frame_id == "map"
    assert (back.stamp.sec, back.stamp.nanosec) == (12, 250_000_000)


@pytest.mark.parametrize("bad", [-1.0, math.nan, math.inf])
def test_bad_stamps_are_refused(bad: float) -> None:
    with pytest.raises(ConversionError, match=str(bad)):
        conv.time_msg(bad)


def test_unknown_field_is_named() -> None:
    with pytest.raises(ConversionError, match="colour"):
        conv.new_message(conv.STRING, colour=1)


def test_truncated_bytes_do_not_decode(ts: conv.Typestore) -> None:
    data = conv.to_cdr(conv.image_from_rgb(np.zeros((2, 2, 3), np.uint8), "c", 0.0), conv.IMAGE, ts)
    with pytest.raises(ConversionError, match="sensor_msgs/msg/Image"):
        conv.from_cdr(data[:30], conv.IMAGE, ts)


# ----------------------------------------------------------------------------- images
@pytest.mark.parametrize("encoding", ["rgb8", "bgr8"])
def test_colour_image_round_trip(ts: conv.Typestore, encoding: str) -> None:
    rgb = np.random.default_rng(1).integers(0, 256, (6, 7, 3), dtype=np.uint8)
    msg = through_cdr(
        conv.image_from_rgb(rgb, conv.CAMERA_FRAME, 3.5, encoding, ts), conv.IMAGE, ts
    )
    assert msg.encoding == encoding and msg.step == 21
    assert msg.header.frame_id == conv.CAMERA_FRAME
    np.testing.assert_array_equal(conv.rgb_from_image(msg), rgb)


def test_bgr8_stores_blue_first(ts: conv.Typestore) -> None:
    rgb = np.array([[[10, 20, 30]]], dtype=np.uint8)
    msg = conv.image_from_rgb(rgb, "c", 0.0, "bgr8", ts)
    assert list(msg.data) == [30, 20, 10]


@pytest.mark.parametrize("encoding", ["16UC1", "32FC1"])
def test_depth_image_round_trip(ts: conv.Typestore, encoding: str) -> None:
    mm = np.random.default_rng(2).integers(0, 9000, (5, 4))
    mm[0, 0] = 0
    depth = (mm.astype(np.float32) / np.float32(1000.0)).astype(np.float32)
    msg = through_cdr(conv.image_from_depth(depth, "d", 1.0, encoding, ts), conv.IMAGE, ts)
    back = conv.depth_from_image(msg)
    assert back.dtype == np.float32
    np.testing.assert_array_equal(back, depth)
    assert back[0, 0] == 0.0


def test_32fc1_non_finite_pixels_read_as_invalid(ts: conv.Typestore) -> None:
    plane = np.array([[1.5, np.nan], [np.inf, -np.inf]], dtype="<f4")
    msg = conv.new_message(
        conv.IMAGE, ts, height=2, width=2, encoding="32FC1", step=8,
        data=np.frombuffer(plane.tobytes(), np.uint8),
    )  # fmt: skip
    np.testing.assert_array_equal(conv.depth_from_image(msg), [[1.5, 0.0], [0.0, 0.0]])


def test_padded_rows_and_big_endian_are_honoured(ts: conv.Typestore) -> None:
    mm = np.array([[1000, 2500, 65535], [1, 0, 300]], dtype=">u2")
    rows = np.zeros((2, 10), dtype=np.uint8)  # step 10: 6 bytes of pixels, 4 of padding
    rows[:, :6] = np.frombuffer(mm.tobytes(), np.uint8).reshape(2, 6)
    rows[:, 6:] = 0xAB
    msg = conv.new_message(
        conv.IMAGE, ts, height=2, width=3, encoding="16UC1", is_bigendian=1, step=10,
        data=rows.ravel(),
    )  # fmt: skip
    msg = through_cdr(msg, conv.IMAGE, ts)
    expected = mm.astype(np.float32) / np.float32(1000.0)
    np.testing.assert_array_equal(conv.depth_from_image(msg), expected)


def test_padded_colour_rows(ts: conv.Typestore) -> None:
    rgb = np.random.default_rng(3).integers(0, 256, (3, 2, 3), dtype=np.uint8)
    rows = np.full((3, 8), 7, dtype=np.uint8)
    rows[:, :6] = rgb.reshape(3, 6)
    msg = conv.new_message(
        conv.IMAGE, ts, height=3, width=2, encoding="rgb8", step=8, data=rows.ravel()
    )
    np.testing.assert_array_equal(conv.rgb_from_image(msg), rgb)


def test_unknown_encoding_is_named(ts: conv.Typestore) -> None:
    msg = conv.new_message(
        conv.IMAGE, ts, height=1, width=1, encoding="yuv422", step=2, data=np.zeros(2, np.uint8)
    )
    with pytest.raises(EncodingError, match="yuv422"):
        conv.depth_from_image(msg)
    with pytest.raises(EncodingError, match="yuv422"):
        conv.rgb_from_image(msg)
    with pytest.raises(EncodingError, match="mono8"):
        conv.image_from_rgb(np.zeros((1, 1, 3), np.uint8), "c", 0.0, "mono8")


def test_wrong_data_length_is_named(ts: conv.Typestore) -> None:
    msg = conv.new_message(
        conv.IMAGE, ts, height=2, width=2, encoding="rgb8", step=6, data=np.zeros(11, np.uint8)
    )
    with pytest.raises(ConversionError, match="needs 12 B of data, got 11"):
        conv.rgb_from_image(msg)
    short_step = conv.new_message(
        conv.IMAGE, ts, height=2, width=2, encoding="16UC1", step=3, data=np.zeros(6, np.uint8)
    )
    with pytest.raises(ConversionError, match="step 3"):
        conv.depth_from_image(short_step)


def test_depth_beyond_16uc1_and_nan_depth_are_refused() -> None:
    with pytest.raises(ConversionError, match="70"):
        conv.image_from_depth(np.array([[70.0]], np.float32), "d", 0.0, "16UC1")
    with pytest.raises(ConversionError, match="NaN"):
        conv.image_from_depth(np.array([[np.nan]], np.float32), "d", 0.0, "32FC1")


# ----------------------------------------------------------------------------- camera info
def test_camera_info_round_trip(ts: conv.Typestore) -> None:
    intr = CameraIntrinsics.from_fov(320, 240, 58.0)
    msg = through_cdr(
        conv.camera_info_from_intrinsics(intr, conv.CAMERA_FRAME, 2.0, ts), conv.CAMERA_INFO, ts
    )
    assert msg.distortion_model == "plumb_bob" and list(msg.d) == [0.0] * 5
    np.testing.assert_array_equal(np.asarray(msg.p).reshape(3, 4)[:, :3], intr.matrix())
    assert conv.intrinsics_from_camera_info(msg) == intr


def test_camera_info_with_distortion_needs_consent(ts: conv.Typestore) -> None:
    msg = conv.camera_info_from_intrinsics(CameraIntrinsics.from_fov(64, 48, 58.0), "c", 0.0, ts)
    msg.d = np.array([0.1, 0.0, 0.0, 0.0, 0.0])
    with pytest.raises(ConversionError, match="0.1"):
        conv.intrinsics_from_camera_info(msg)
    assert conv.intrinsics_from_camera_info(msg, ignore_distortion=True).width == 64


# ----------------------------------------------------------------------------- TF, odometry
def test_odometry_round_trip(ts: conv.Typestore) -> None:
    odom = Odometry(Pose2D(1.25, -3.5, 2.0), 0.3, -0.75, 41.5)
    msg = through_cdr(conv.odometry_msg(odom, typestore=ts), conv.ODOMETRY, ts)
    assert (msg.header.frame_id, msg.child_frame_id) == ("odom", "base_link")
    back = conv.odometry_from_msg(msg)
    assert back.pose_odom.x_m == 1.25 and back.pose_odom.y_m == -3.5
    assert back.pose_odom.yaw_rad == pytest.approx(2.0, abs=1e-12)
    assert (back.linear_mps, back.angular_radps, back.stamp_s) == (0.3, -0.75, 41.5)


def test_tf_round_trip(ts: conv.Typestore) -> None:
    transforms = [
        conv.Transform2D("map", "odom", Pose2D(0.5, 0.25, -0.1), 10.0),
        conv.Transform2D("odom", "base_link", Pose2D(-2.0, 4.0, 3.0), 10.5),
    ]
    back = conv.transforms_from_tf(
        through_cdr(conv.tf_message(transforms, ts), conv.TF_MESSAGE, ts)
    )
    assert [(t.parent_frame, t.child_frame, t.stamp_s) for t in back] == [
        ("map", "odom", 10.0),
        ("odom", "base_link", 10.5),
    ]
    for a, b in zip(transforms, back, strict=True):
        assert (b.pose.x_m, b.pose.y_m) == (a.pose.x_m, a.pose.y_m)
        assert b.pose.yaw_rad == pytest.approx(a.pose.yaw_rad, abs=1e-12)


def test_static_transform_round_trip_of_the_camera_mount(ts: conv.Typestore) -> None:
    from perception.sensors import CameraMount

    mount = CameraMount(0.1, -0.05, 0.5, 0.3, 0.2)
    rotation = mount.rotation_base_from_optical()
    msg = conv.static_transform_msg(
        "base_link", "camera_color_optical_frame", mount.translation_m(), rotation, 2.0, ts
    )
    back = through_cdr(msg, conv.TRANSFORM_STAMPED, ts)
    assert (back.header.frame_id, back.child_frame_id) == (
        "base_link",
        "camera_color_optical_frame",
    )
    t = back.transform.translation
    assert (t.x, t.y, t.z) == (0.1, -0.05, 0.5)
    np.testing.assert_allclose(
        conv.rotation_from_quaternion(back.transform.rotation), rotation, atol=1e-12
    )
    # A level camera's optical frame is REP 103's: z forward, x right, y down.
    level = CameraMount().rotation_base_from_optical()
    x, y, z, w = conv.quaternion_from_rotation(level)
    assert (x, y, z, w) == pytest.approx((-0.5, 0.5, -0.5, 0.5))


@given(st.floats(-3.1, 3.1), st.floats(-1.5, 1.5), st.floats(-3.1, 3.1))
def test_quaternion_of_any_rotation_gives_it_back(yaw: float, pitch: float, roll: float) -> None:
    cy, sy, cp, sp = math.cos(yaw), math.sin(yaw), math.cos(pitch), math.sin(pitch)
    cr, sr = math.cos(roll), math.sin(roll)
    rz = np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]])
    ry = np.array([[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]])
    rx = np.array([[1.0, 0.0, 0.0], [0.0, cr, -sr], [0.0, sr, cr]])
    rotation = rz @ ry @ rx
    x, y, z, w = conv.quaternion_from_rotation(rotation)
    assert w >= 0.0 and math.isclose(x * x + y * y + z * z + w * w, 1.0, abs_tol=1e-12)
    q = conv.new_message("geometry_msgs/msg/Quaternion", x=x, y=y, z=z, w=w)
    np.testing.assert_allclose(conv.rotation_from_quaternion(q), rotation, atol=1e-12)


def test_a_reflection_or_a_bad_translation_is_refused() -> None:
    with pytest.raises(ConversionError, match="not a rotation"):
        conv.quaternion_from_rotation(np.diag([1.0, 1.0, -1.0]))
    with pytest.raises(ConversionError, match="3 finite numbers"):
        conv.static_transform_msg("a", "b", np.array([0.0, math.nan, 0.0]), np.eye(3), 0.0)


# ----------------------------------------------------------------------------- cmd_vel, bool
def test_twist_round_trips(ts: conv.Typestore) -> None:
    back = through_cdr(conv.twist_msg(0.25, -1.5, ts), conv.TWIST, ts)
    assert conv.velocity_from_twist(back) == (0.25, -1.5)
    assert (back.linear.y, back.linear.z, back.angular.x, back.angular.y) == (0, 0, 0, 0)
    stamped = through_cdr(
        conv.twist_stamped_msg(0.5, 0.75, "base_link", 3.5, ts), conv.TWIST_STAMPED, ts
    )
    assert conv.velocity_from_twist(stamped) == (0.5, 0.75)
    assert stamped.header.frame_id == "base_link"
    assert conv.seconds_from_time(stamped.header.stamp) == 3.5
    with pytest.raises(ConversionError, match="inf"):
        conv.twist_msg(math.inf, 0.0, ts)


@pytest.mark.parametrize("value", [False, True])
def test_bool_round_trip(ts: conv.Typestore, value: bool) -> None:
    assert conv.bool_from_msg(through_cdr(conv.bool_msg(value, ts), conv.BOOL, ts)) is value


@given(
    st.floats(-3.1, 3.1),
    st.floats(-1.2, 1.2),
    st.floats(-1.2, 1.2),
)
def test_yaw_of_a_tilted_quaternion_is_its_zyx_yaw(yaw: float, pitch: float, roll: float) -> None:
    # q = q_z(yaw) · q_y(pitch) · q_x(roll), the Z-Y-X Euler convention.
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    q = conv.new_message(
        "geometry_msgs/msg/Quaternion",
        x=sr * cp * cy - cr * sp * sy,
        y=cr * sp * cy + sr * cp * sy,
        z=cr * cp * sy - sr * sp * cy,
        w=cr * cp * cy + sr * sp * sy,
    )
    assert conv.yaw_from_quaternion(q) == pytest.approx(yaw, abs=1e-9)


def test_zero_quaternion_is_refused() -> None:
    q = conv.new_message("geometry_msgs/msg/Quaternion", w=0.0)
    with pytest.raises(ConversionError, match="no direction"):
        conv.yaw_from_quaternion(q)


# ----------------------------------------------------------------------------- scans
def test_laser_scan_round_trip(ts: conv.Typestore) -> None:
    ranges = np.array([0.5, 1.25, np.inf, 3.0, np.nan], dtype=np.float32)
    scan = LaserScan(-0.5, 0.5, 0.25, 0.125, 8.0, ranges, stamp_s=7.25)
    msg = through_cdr(conv.laser_scan_msg(scan, typestore=ts), conv.LASER_SCAN, ts)
    assert msg.header.frame_id == conv.LASER_FRAME
    back = conv.laser_scan_from_msg(msg)
    assert (back.angle_min, back.angle_max, back.angle_increment) == (-0.5, 0.5, 0.25)
    assert (back.range_min, back.range_max, back.stamp_s) == (0.125, 8.0, 7.25)
    np.testing.assert_array_equal(back.ranges, ranges)


def test_laser_scan_angles_become_float32() -> None:
    scan = LaserScan(-math.pi, math.pi, 2 * math.pi / 360, 0.1, 5.0, np.ones(360, np.float32))
    back = conv.laser_scan_from_msg(through_cdr(conv.laser_scan_msg(scan), conv.LASER_SCAN, None))
    assert back.angle_increment == pytest.approx(scan.angle_increment, rel=1e-7)


# ----------------------------------------------------------------------------- occupancy
def _mapped_grid() -> OccupancyGrid:
    grid = OccupancyGrid.growing(0.05)
    angles = np.linspace(-math.pi, math.pi, 180, endpoint=False)
    ranges = np.where(np.abs(angles) < 1.0, 2.0, np.inf).astype(np.float32)
    scan = LaserScan(-math.pi, math.pi, float(angles[1] - angles[0]), 0.1, 4.0, ranges)
    grid.update(scan, Pose2D(-1.3, 0.7, 0.4))
    return grid


def test_occupancy_grid_round_trip(ts: conv.Typestore) -> None:
    grid = _mapped_grid()
    msg = through_cdr(conv.occupancy_grid_msg(grid, 5.0, typestore=ts), conv.OCCUPANCY_GRID, ts)
    geometry, values = conv.occupancy_values_from_msg(msg)
    assert geometry == grid.geometry  # the resolution comes back as 0.05, not 0.0500000007
    np.testing.assert_array_equal(values, grid.to_ros())
    assert {-1, 0}.isdisjoint({int(v) for v in values[grid.occupied_mask()]})
    rebuilt = conv.occupancy_grid_from_msg(msg)
    np.testing.assert_array_equal(rebuilt.to_ros(), grid.to_ros())


def test_occupancy_row_zero_is_the_smallest_y(ts: conv.Typestore) -> None:
    g = GridGeometry(0.5, -1.0, 2.0, 3, 2)
    log_odds = np.zeros(g.shape, np.float32)
    log_odds[0, 2] = 3.0  # the cell at x ∈ [0, 0.5), y ∈ [2, 2.5)
    msg = conv.occupancy_grid_msg(OccupancyGrid(g, log_odds), 0.0, typestore=ts)
    assert (msg.info.origin.position.x, msg.info.origin.position.y) == (-1.0, 2.0)
    assert int(np.asarray(msg.data)[2]) > 90 and int(np.asarray(msg.data)[5]) == -1


def test_rotated_or_short_grid_is_refused(ts: conv.Typestore) -> None:
    msg = conv.occupancy_grid_msg(_mapped_grid(), 0.0, typestore=ts)
    msg.data = np.asarray(msg.data)[:-1]
    with pytest.raises(ConversionError, match="cells, got"):
        conv.occupancy_values_from_msg(msg)
    msg = conv.occupancy_grid_msg(_mapped_grid(), 0.0, typestore=ts)
    msg.info.origin.orientation = conv.quaternion_from_yaw(0.5, ts)
    with pytest.raises(ConversionError, match="rotated by 0.5"):
        conv.occupancy_values_from_msg(msg)


# ----------------------------------------------------------------------------- markers
def _semantic_map() -> SemanticMap:
    g = GridGeometry(0.5, 1.0, -2.0, 6, 4)
    rooms = np.zeros(g.shape, np.int32)
    rooms[:, :3], rooms[:, 3:] = 1, 2
    categories = np.full(g.shape, -1, np.int16)
    categories[:, :3] = CATEGORIES.index("office")
    categories[:, 3:5] = CATEGORIES.index("corridor")
    categories[1:3, 2:4] = CATEGORIES.index("doorway")
    p_office = np.full(8, 0.02)
    p_office[CATEGORIES.index("office")] = 0.86
    place = PlaceObservation(Pose2D(1.8, -1.2, 0.0), p_office)
    beliefs = {1: RoomBelief(1, place.probabilities, (place,))}
    return SemanticMap(g, rooms, beliefs, categories, np.zeros(g.shape, bool), (place,))


def test_semantic_map_markers_round_trip(ts: conv.Typestore) -> None:
    smap = _semantic_map()
    msg = through_cdr(conv.semantic_map_markers(smap, 9.0, typestore=ts), conv.MARKER_ARRAY, ts)
    np.testing.assert_array_equal(conv.categories_from_markers(msg, smap.geometry), smap.categories)
    assert conv.room_labels_from_markers(msg) == {1: "office 0.86"}
    cubes = {m.id: m for m in msg.markers if m.ns == conv.SEMANTIC_NS}
    assert sorted(cubes) == list(range(8))
    office = cubes[CATEGORIES.index("office")]
    assert office.type == office.CUBE_LIST and office.action == office.ADD
    assert office.scale.x == 0.5
    rgb = CATEGORY_COLOURS["office"]
    assert tuple(round(c * 255) for c in (office.color.r, office.color.g, office.color.b)) == rgb
    assert cubes[CATEGORIES.index("water_room")].action == office.DELETE
    places = [m for m in msg.markers if m.ns == conv.PLACES_NS]
    assert len(places) == 1 and (places[0].points[0].x, places[0].points[0].y) == (1.8, -1.2)


def test_frontier_markers_round_trip(ts: conv.Typestore) -> None:
    pts = [(1.5, -2.25), (0.125, 7.0)]
    msg = through_cdr(conv.frontier_markers(pts, 1.0, typestore=ts), conv.MARKER_ARRAY, ts)
    np.testing.assert_array_equal(conv.frontiers_from_markers(msg), pts)
    empty = through_cdr(conv.frontier_markers([], 1.0, typestore=ts), conv.MARKER_ARRAY, ts)
    assert conv.frontiers_from_markers(empty).shape == (0, 2)
    assert empty.markers[0].action == empty.markers[0].DELETE
    cells = np.array([[0.05, 0.15], [0.25, -0.35], [1.05, 2.0]])
    both = through_cdr(
        conv.frontier_markers(pts, 1.0, typestore=ts, cells_xy_m=cells), conv.MARKER_ARRAY, ts
    )
    assert [m.ns for m in both.markers] == [conv.FRONTIER_NS, conv.FRONTIER_CELLS_NS]
    np.testing.assert_array_equal(conv.frontiers_from_markers(both), pts)
    np.testing.assert_array_equal(conv.frontiers_from_markers(both, conv.FRONTIER_CELLS_NS), cells)


# ----------------------------------------------------------------------------- JSON strings
def test_json_string_round_trip(ts: conv.Typestore) -> None:
    payload = {"place": 3, "label": "office", "p": [0.5, 0.25], "nested": {"ok": True}}
    back = conv.json_from_string_msg(
        through_cdr(conv.json_string_msg(payload, ts), conv.STRING, ts)
    )
    assert back == payload


def test_bad_json_payloads_are_refused() -> None:
    with pytest.raises(ConversionError, match="not JSON"):
        conv.json_from_string_msg(conv.new_message(conv.STRING, data="{oops"))
    with pytest.raises(ConversionError, match="not an object"):
        conv.json_from_string_msg(conv.new_message(conv.STRING, data="[1, 2]"))
    with pytest.raises(ConversionError, match="JSON-serialisable"):
        conv.json_string_msg({"x": math.nan})
