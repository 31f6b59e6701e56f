"""Virtual laser: a hand-computed point cloud, pointcloud_to_laserscan rules, real Kinect depth."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import cv2
import numpy as np
import pytest

from perception.errors import SensorDataError
from perception.sensors import CameraIntrinsics, CameraMount
from perception.virtual_laser import VirtualLaser, VirtualLaserParams

# A 5 × 2 camera, fx = 2, fy = 20, centre (2, 0.5), level at 0.28 m: pixel (v, u) at depth d is
# the base-frame point (d, −(u − 2)/2 · d, 0.28 − (v − 0.5)/20 · d).
TINY = CameraIntrinsics(fx=2.0, fy=20.0, cx=2.0, cy=0.5, width=5, height=2)
LEVEL = CameraMount(z_m=0.28)
DEPTH = np.array([[1.0, np.nan, 1.8, 0.0, 4.0], [1.0, 3.0, 9.0, 1.2, 0.5]], np.float32)
# Points, by hand (x, y, z; r = hypot(x, y); angle = atan2(y, x)):
#  (0,0) d 1.0 → (1, 1, 0.305)      r √2     angle  0.785  kept
#  (0,1) NaN, (0,3) zero            skipped
#  (0,2) d 1.8 → (1.8, 0, 0.3025)   r 1.8    angle  0      kept
#  (0,4) d 4.0 → (4, −4, 0.38)      above max_height 0.33 (and r 5.66 > 3.5)
#  (1,0) d 1.0 → (1, 1, 0.255)      r √2     angle  0.785  kept
#  (1,1) d 3.0 → (3, 1.5, 0.205)    r 3.354  angle  0.464  kept
#  (1,2) d 9.0 → (9, 0, 0.055)      below min_height 0.23
#  (1,3) d 1.2 → (1.2, −0.6, 0.25)  r √1.8   angle −0.464  kept
#  (1,4) d 0.5 → (0.5, −0.5, 0.305) r 0.707 < range_min 0.8
# Rays of angle_min −1.5, increment π/4: [−1.5, −0.715) [−0.715, 0.071) [0.071, 0.856) [0.856, …]
PARAMS = VirtualLaserParams(angle_min_rad=-1.5, angle_max_rad=1.5, angle_increment_rad=math.pi / 4)


def test_hand_computed_point_cloud() -> None:
    scan = VirtualLaser(TINY, LEVEL, PARAMS).scan(DEPTH, stamp_s=3.0)
    assert scan.ranges.tolist() == pytest.approx(
        [math.inf, math.sqrt(1.8), math.sqrt(2.0), math.inf]
    )
    assert (scan.angle_min, scan.angle_increment, scan.range_min, scan.range_max) == (
        -1.5,
        math.pi / 4,
        0.8,
        3.5,
    )
    assert scan.stamp_s == 3.0
    points = VirtualLaser(TINY, LEVEL, PARAMS).points_base(DEPTH)
    assert points[5].tolist() == pytest.approx([1.0, 1.0, 0.255])
    assert points[6].tolist() == pytest.approx([3.0, 1.5, 0.205])


def test_no_return_value_without_use_inf() -> None:
    params = VirtualLaserParams(
        angle_min_rad=-1.5,
        angle_max_rad=1.5,
        angle_increment_rad=math.pi / 4,
        use_inf=False,
        inf_epsilon=0.5,
    )
    scan = VirtualLaser(TINY, LEVEL, params).scan(DEPTH)
    assert scan.ranges[[0, 3]].tolist() == [4.0, 4.0]


def test_ray_count_is_ceil_and_the_index_is_clamped() -> None:
    # Span 1.5 rad / 0.5 rad = 3 rays exactly; a point at angle_max = 0 lands on index 3,
    # which the original would write past the end: here it goes to the last ray.
    params = VirtualLaserParams(angle_min_rad=-1.5, angle_max_rad=0.0, angle_increment_rad=0.5)
    assert params.ray_count == 3
    assert (
        VirtualLaserParams(angle_min_rad=-1.5, angle_max_rad=0.1, angle_increment_rad=0.5).ray_count
        == 4
    )
    depth = np.full((2, 5), np.nan, np.float32)
    depth[0, 2] = 1.8  # straight ahead: angle exactly 0
    scan = VirtualLaser(TINY, LEVEL, params).scan(depth)
    assert scan.ranges.tolist() == [math.inf, math.inf, pytest.approx(1.8)]


def test_height_is_measured_from_the_floor_in_the_base_frame() -> None:
    # The same depth seen from a camera 0.1 m higher: row 0 (z 0.405) now leaves the slice.
    scan = VirtualLaser(TINY, CameraMount(z_m=0.38), PARAMS).scan(DEPTH)
    # (1,0) z 0.355 and (1,3) z 0.35 leave too; (1,1) z 0.305 stays.
    assert scan.ranges.tolist() == pytest.approx(
        [math.inf, math.inf, math.hypot(3.0, 1.5), math.inf]
    )


def test_mount_yaw_turns_the_scan() -> None:
    mount = CameraMount(z_m=0.28, yaw_rad=math.pi / 2)  # looking left
    depth = np.full((2, 5), np.nan, np.float32)
    depth[0, 2] = 2.0
    params = VirtualLaserParams(angle_min_rad=0.0, angle_max_rad=math.pi, angle_increment_rad=0.1)
    scan = VirtualLaser(TINY, mount, params).scan(depth)
    i = int(np.flatnonzero(np.isfinite(scan.ranges))[0])
    assert scan.angles_rad()[i] <= math.pi / 2 < scan.angles_rad()[i] + 0.1
    assert scan.ranges[i] == pytest.approx(2.0)


def test_for_camera_leaves_no_ray_empty_in_front_of_a_wall() -> None:
    for width, height in ((320, 240), (640, 480)):
        intr = CameraIntrinsics.from_fov(width, height, 58.0)
        laser = VirtualLaser(intr, CameraMount(z_m=0.5))
        scan = laser.scan(np.full((height, width), 2.0, np.float32))
        assert np.all(np.isfinite(scan.ranges))
        # A flat wall 2 m ahead: range = 2 / cos(angle) at each ray (to within one ray width).
        lo, hi = scan.angles_rad(), scan.angles_rad() + scan.angle_increment
        near = np.where(lo * hi < 0, 0.0, np.minimum(np.abs(lo), np.abs(hi)))
        far = np.maximum(np.abs(lo), np.abs(hi))
        assert np.all(scan.ranges >= 2.0 / np.cos(near) - 1e-4)
        assert np.all(scan.ranges <= 2.0 / np.cos(far) + 1e-4)


def test_bad_input_raises() -> None:
    laser = VirtualLaser(TINY, LEVEL, PARAMS)
    with pytest.raises(SensorDataError, match=r"shape \(2, 5\)"):
        laser.scan(np.zeros((3, 5), np.float32))
    with pytest.raises(SensorDataError, match="float metres"):
        laser.scan(np.zeros((2, 5), np.uint16))
    with pytest.raises(SensorDataError, match="min_height"):
        VirtualLaserParams(min_height_m=0.5, max_height_m=0.2)
    with pytest.raises(SensorDataError, match="angle_increment"):
        VirtualLaserParams(angle_increment_rad=0.0)
    with pytest.raises(SensorDataError, match="range"):
        VirtualLaserParams(range_min_m=4.0)


def _reference_scan(
    depth: np.ndarray, intr: CameraIntrinsics, mount: CameraMount, p: VirtualLaserParams
) -> np.ndarray:
    """pointcloud_to_laserscan written out per pixel in plain Python (float64)."""
    rot = mount.rotation_base_from_optical().tolist()
    t = mount.translation_m().tolist()
    n = math.ceil((p.angle_max_rad - p.angle_min_rad) / p.angle_increment_rad)
    out = [math.inf] * n
    for v in range(intr.height):
        for u in range(intr.width):
            d = float(depth[v, u])
            if not d > 0.0 or math.isinf(d):
                continue
            o = ((u - intr.cx) / intr.fx * d, (v - intr.cy) / intr.fy * d, d)
            x, y, z = (
                t[i] + rot[i][0] * o[0] + rot[i][1] * o[1] + rot[i][2] * o[2] for i in range(3)
            )
            if z > p.max_height_m or z < p.min_height_m:
                continue
            r = math.hypot(x, y)
            if r < p.range_min_m or r > p.range_max_m:
                continue
            angle = math.atan2(y, x)
            if angle < p.angle_min_rad or angle > p.angle_max_rad:
                continue
            i = min(int((angle - p.angle_min_rad) / p.angle_increment_rad), n - 1)
            out[i] = min(out[i], r)
    return np.array(out)


TUM = CameraIntrinsics(fx=517.3, fy=516.5, cx=318.6, cy=255.3, width=640, height=480)


def _tum_depths(shared_data: Path) -> list[np.ndarray]:
    folder = shared_data / "rgbd" / "tum_fr1_rpy" / "depth"
    files = sorted(folder.glob("*.png"))
    assert len(files) == 16
    return [cv2.imread(str(f), cv2.IMREAD_UNCHANGED).astype(np.float32) / 5000.0 for f in files]


def _compare(depth: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    # The Kinect held as if on a robot: 0.5 m up, pitched 0.1 rad down; slice 0.18–0.38 m.
    mount = CameraMount(z_m=0.5, pitch_rad=0.1)
    params = VirtualLaserParams.for_camera(TUM, mount, min_height_m=0.18, max_height_m=0.38)
    fast = VirtualLaser(TUM, mount, params).scan(depth).ranges.astype(np.float64)
    return fast, _reference_scan(depth, TUM, mount, params)


def _assert_agree(fast: np.ndarray, ref: np.ndarray) -> None:
    assert fast.shape == ref.shape
    assert np.count_nonzero(np.isfinite(ref)) > 0.3 * ref.size  # the frame does hit the slice
    with np.errstate(invalid="ignore"):
        same = (np.isinf(fast) & np.isinf(ref)) | (np.abs(fast - ref) <= 1e-4)
    # Float32 round-off may move a point lying exactly on a slice or ray border.
    assert np.mean(same) >= 0.99


def test_real_kinect_frame_matches_a_per_pixel_reference(shared_data: Path) -> None:
    depth = _tum_depths(shared_data)[0]
    _assert_agree(*_compare(depth))


def test_all_real_kinect_frames_match_the_reference(shared_data: Path) -> None:
    for depth in _tum_depths(shared_data):
        _assert_agree(*_compare(depth))


def test_floor_seen_and_near_blocked_tell_far_from_too_close() -> None:

    intr = CameraIntrinsics.from_fov(64, 48, 58.0)
    mount = CameraMount(z_m=0.5)
    laser = VirtualLaser(intr, mount)
    v = np.arange(48, dtype=np.float64)[:, None] * np.ones((1, 64))
    # An empty room: pixels below the horizon see the floor (depth = h·fy / (v − cy)),
    # beyond 3.5 m they read 0, and so does everything above the horizon.
    with np.errstate(divide="ignore"):
        floor = np.where(v > intr.cy, 0.5 * intr.fy / (v - intr.cy), 0.0)
    empty = np.where((floor >= 0.8) & (floor <= 3.5), floor, 0.0).astype(np.float32)
    assert laser.floor_seen(empty).all()
    assert not laser.near_blocked(empty).any()
    # A chair seat 0.5 m ahead across the left half: it reads 0 (too close) where the floor
    # would have been in range, so those rays are blocked, and the floor there is hidden.
    seat = empty.copy()
    seat[:, :32] = 0.0
    blocked = laser.near_blocked(seat)
    assert blocked.any() and not blocked.all()
    assert not (laser.floor_seen(seat) & blocked).any()


def test_band_seen_from_is_where_the_lowest_pixels_reach_the_band_bottom() -> None:
    intr = CameraIntrinsics.from_fov(160, 120, 58.0)
    params = {"min_height_m": 0.03, "max_height_m": 0.55}
    level = VirtualLaser(
        intr,
        CameraMount(z_m=0.5),
        VirtualLaserParams.for_camera(intr, CameraMount(z_m=0.5), **params),
    )
    reach = level.band_seen_from_m
    assert reach.shape == (level.params.ray_count,) and not reach.flags.writeable
    # The bottom pixel row looks (H − 1 − cy)/fy down: it meets 3 cm above the floor after
    # 0.47 m of drop, 1.14 m ahead in the middle of the image, farther towards its edges.
    middle = 0.47 * intr.fy / (intr.height - 1 - intr.cy)
    assert reach[reach.size // 2] == pytest.approx(middle, rel=1e-4)
    assert reach.min() == pytest.approx(middle, rel=1e-4)
    assert reach[0] > 1.1 * middle and reach[-1] > 1.1 * middle
    # Tilted down, the camera sees the floor band nearer; tilted up past half its vertical
    # field of view, no pixel looks down to it, and the rays vouch for nothing.
    down = CameraMount(z_m=0.5, pitch_rad=math.radians(15.0))
    tilted = VirtualLaser(intr, down, VirtualLaserParams.for_camera(intr, down, **params))
    assert tilted.band_seen_from_m.max() < middle
    up = CameraMount(z_m=0.5, pitch_rad=-math.radians(30.0))
    sky = VirtualLaser(intr, up, VirtualLaserParams.for_camera(intr, up, **params))
    assert (sky.band_seen_from_m == sky.params.range_max_m).all()


def _array_reference(
    laser: VirtualLaser, depth: np.ndarray, near_m: float, tolerance_m: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """scan, floor_seen and near_blocked as NumPy array code (what the compiled kernels
    replaced, kept as their reference): the ranges, and the two per-ray masks."""
    p = laser.params
    o, dirs = laser._origin, laser._dir
    d = depth.astype(np.float32).reshape(-1)

    def rays_towards(angle: np.ndarray) -> np.ndarray:
        inside = (angle >= p.angle_min_rad) & (angle <= p.angle_max_rad)
        index = np.floor((angle[inside] - p.angle_min_rad) / p.angle_increment_rad)
        mask = np.zeros(p.ray_count, dtype=bool)
        mask[np.clip(index.astype(np.int64), 0, p.ray_count - 1)] = True
        return mask

    def base_xy(keep: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        dd = d[keep].astype(np.float64)
        return float(o[0]) + dirs[0, keep] * dd, float(o[1]) + dirs[1, keep] * dd

    with np.errstate(invalid="ignore"):
        z = o[2] + dirs[2] * d
        x, y = base_xy(np.flatnonzero((z >= p.min_height_m) & (z <= p.max_height_m) & (d > 0)))
        r, angle = np.hypot(x, y), np.arctan2(y, x)
        ok = np.isfinite(r) & (r >= p.range_min_m) & (r <= p.range_max_m)
        ok &= (angle >= p.angle_min_rad) & (angle <= p.angle_max_rad)
        index = np.floor((angle[ok] - p.angle_min_rad) / p.angle_increment_rad).astype(np.int64)
        ranges = np.full(p.ray_count, np.inf if p.use_inf else p.range_max_m + p.inf_epsilon)
        ranges = ranges.astype(np.float32)
        np.minimum.at(ranges, np.clip(index, 0, p.ray_count - 1), r[ok].astype(np.float32))
        fx, fy = base_xy(np.flatnonzero((np.abs(z) <= tolerance_m) & (d > 0)))
        near = np.hypot(fx, fy) <= near_m
        floor = rays_towards(np.arctan2(fy[near], fx[near]))
        floor_depth = -o[2] / dirs[2]
    in_range = (dirs[2] < 0) & (floor_depth >= p.range_min_m) & (floor_depth <= p.range_max_m)
    suspect = np.flatnonzero((~(d > 0) | ~np.isfinite(d)) & in_range)
    blocked = rays_towards(np.arctan2(dirs[1, suspect], dirs[0, suspect]))
    return ranges, floor, blocked


def _assert_same_as_array_code(laser: VirtualLaser, depth: np.ndarray) -> None:
    ranges, floor, blocked = _array_reference(laser, depth, 1.6, 0.05)
    np.testing.assert_array_equal(laser.scan(depth).ranges, ranges)
    np.testing.assert_array_equal(laser.floor_seen(depth, 1.6, 0.05), floor)
    np.testing.assert_array_equal(laser.near_blocked(depth), blocked)
    assert np.isfinite(ranges).any() and floor.any()  # the frame exercises both


def test_kernels_give_the_array_codes_numbers_on_real_kinect_frames(shared_data: Path) -> None:
    mount = CameraMount(z_m=0.5, pitch_rad=0.1)
    params = VirtualLaserParams.for_camera(TUM, mount, min_height_m=0.03, max_height_m=0.55)
    laser = VirtualLaser(TUM, mount, params)
    for depth in _tum_depths(shared_data):
        _assert_same_as_array_code(laser, depth)


@pytest.mark.parametrize(
    "mount",
    [CameraMount(z_m=0.5), CameraMount(x_m=0.12, y_m=-0.03, z_m=0.45, yaw_rad=0.3)],
    ids=["above the base origin (fixed rays)", "off the origin (rays per point)"],
)
def test_kernels_give_the_array_codes_numbers_on_noisy_frames(mount: CameraMount) -> None:
    # The robot's sensing frame (160 × 120; band 0.03–0.55 m) on walls at random depths,
    # with holes (0), NaN, inf and negative readings sprinkled in.
    intr = CameraIntrinsics.from_fov(160, 120, 58.0)
    params = VirtualLaserParams.for_camera(intr, mount, min_height_m=0.03, max_height_m=0.55)
    laser = VirtualLaser(intr, mount, params)
    assert laser._reach.size == (intr.width * intr.height if mount.x_m == 0 else 0)
    rng = np.random.default_rng(7)
    for _ in range(20):
        depth = rng.uniform(0.5, 4.0, (120, 160)).astype(np.float32)
        spoil = rng.random(depth.shape)
        depth[spoil < 0.05] = 0.0
        depth[(spoil >= 0.05) & (spoil < 0.07)] = np.nan
        depth[(spoil >= 0.07) & (spoil < 0.08)] = np.inf
        depth[(spoil >= 0.08) & (spoil < 0.09)] = -1.0
        _assert_same_as_array_code(laser, depth)
    no_inf = VirtualLaser(intr, mount, replace(params, use_inf=False))  # no return: 4.5 m
    _assert_same_as_array_code(no_inf, rng.uniform(0.5, 9.0, (120, 160)).astype(np.float32))
