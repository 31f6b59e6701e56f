"""The simulated Xtion: MuJoCo off-screen RGB + metric depth from the robot's camera.

Images are 320×240 by default (640×480 available) with a 58° horizontal field of view and
square pixels; depth is metric along the optical axis, 0 outside 0.8–3.5 m, with optional
range-dependent noise. A renderer belongs to the thread that created it (EGL's rule).

Software GL pays per geom, so each frame leaves out the static geoms that cannot change it:
every frame those wholly outside the horizontal field of view (a level camera's image column
depends only on the bearing), and depth-only frames for sensing (`render_depth`) also those
wholly above the camera and the height that must stay exact (a sight line from the camera to
a lower point stays below both) and those wholly beyond the depth range.

Depth-only frames are also drawn flat (MuJoCo's segmentation pass: no lighting, textures,
skybox or reflections), which only the colour buffer shows, and without the transparent
geoms, which the lit pass draws without writing depth: the depth is the same, at about 60 %
of the time.
"""

from __future__ import annotations

import math
import os
import threading
from dataclasses import dataclass
from types import ModuleType, TracebackType
from typing import Any

import numba
import numpy as np

from mapping.geometry import Pose2D
from mission.backends.sim.errors import RenderError
from mission.backends.sim.render_gl import import_mujoco
from mission.backends.sim.scene import CAMERA_NAME, DEFAULT_MOUNT, ROBOT_BODY, Scene, fovy_deg
from perception.sensors import (
    XTION_DEPTH_RANGE_M,
    XTION_HFOV_DEG,
    CameraIntrinsics,
    CameraMount,
    DepthFrame,
    RgbdFrame,
)

DEFAULT_SIZE = (320, 240)
"""Default image size (width, height) [px]."""

_HIDDEN_GROUP = 5
"""Geom group of the geoms a depth-only frame leaves out (MuJoCo draws groups 0–2 by default)."""


@dataclass(frozen=True)
class DepthNoise:
    """Axial depth noise with standard deviation σ(z) = base + quad·(z − offset)² [m].

    The defaults are the Kinect/Xtion structured-light model of Nguyen et al. (2012).
    """

    base_m: float = 0.0012
    quad_per_m: float = 0.0019
    offset_m: float = 0.4

    def sigma_m(self, depth_m: np.ndarray) -> np.ndarray:
        """σ [m] for each depth [m], same shape."""
        return self.base_m + self.quad_per_m * (depth_m - self.offset_m) ** 2


def load_model(scene: Scene) -> Any:
    """Compile a scene into a `mujoco.MjModel` (RenderError naming MuJoCo's complaint)."""
    mujoco = import_mujoco()
    try:
        return mujoco.MjModel.from_xml_string(scene.xml, scene.assets)
    except ValueError as err:
        raise RenderError(f"the scene does not compile: {str(err).splitlines()[0]}") from err


def _camera_quat(mount: CameraMount, mujoco: ModuleType) -> np.ndarray:
    """MuJoCo camera orientation (w, x, y, z) in the base frame for `mount`.

    A MuJoCo camera looks along its −z with +y up; the optical frame looks along +z with
    +y down, so the two differ by a half turn about x.
    """
    flip = np.diag([1.0, -1.0, -1.0])
    rot = mount.rotation_base_from_optical() @ flip
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, rot.reshape(-1))
    return quat


class RgbdCamera:
    """Renders `RgbdFrame`s of a compiled scene from the robot's camera.

    `model`: a `mujoco.MjModel` from `load_model`; the robot is placed with `set_pose`.
    `depth_noise` needs `rng`. exact_below_m [m]: `render_depth` may leave out what cannot
    change a depth below this height (module docstring); inf leaves out only what is beyond
    the depth range. `cull=False` draws every geom (the reference the culling is tested
    against). Close it (or use `with`) to free the GL context.
    """

    def __init__(
        self,
        model: Any,
        *,
        width: int = DEFAULT_SIZE[0],
        height: int = DEFAULT_SIZE[1],
        hfov_deg: float = XTION_HFOV_DEG,
        depth_range_m: tuple[float, float] = XTION_DEPTH_RANGE_M,
        mount: CameraMount = DEFAULT_MOUNT,
        depth_noise: DepthNoise | None = None,
        rng: np.random.Generator | None = None,
        exact_below_m: float = math.inf,
        cull: bool = True,
    ) -> None:
        self._mujoco: ModuleType = import_mujoco()
        mujoco = self._mujoco
        if width > model.vis.global_.offwidth or height > model.vis.global_.offheight:
            raise RenderError(
                f"image {width}x{height} exceeds the scene's off-screen buffer "
                f"{model.vis.global_.offwidth}x{model.vis.global_.offheight}"
            )
        if depth_noise is not None and rng is None:
            raise RenderError("depth noise needs an np.random.Generator (rng)")
        self.intrinsics = CameraIntrinsics.from_fov(width, height, hfov_deg)
        self.mount = mount
        self.depth_range_m = depth_range_m
        self._noise = depth_noise
        self._rng = rng
        self._model = model
        self._cam_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, CAMERA_NAME)
        body_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, ROBOT_BODY)
        if self._cam_id < 0 or body_id < 0:
            raise RenderError(f"the model has no camera {CAMERA_NAME!r} on body {ROBOT_BODY!r}")
        self._mocap_id = int(model.body_mocapid[body_id])
        # Cameras may share a model, so each puts its own optics in before every frame.
        self._fovy_deg = fovy_deg(width, height, hfov_deg)
        self._cam_pos = mount.translation_m()
        self._cam_quat = _camera_quat(mount, mujoco)
        self._apply_optics()
        self._data = mujoco.MjData(model)
        mujoco.mj_forward(model, self._data)
        self.exact_below_m = exact_below_m
        self._cull = cull
        self._half_hfov_rad = math.radians(hfov_deg) / 2.0
        self._cull_static(max(exact_below_m, mount.z_m))
        self._thread = threading.get_ident()
        # One render pass gives both colour and depth buffers, so this drives MuJoCo's
        # renderer directly instead of mujoco.Renderer (which renders twice for RGB-D).
        backend = os.environ.get("MUJOCO_GL", "")
        try:
            self._gl = mujoco.GLContext(width, height)
        except Exception as err:  # mujoco raises bare RuntimeError/FatalError subclasses
            raise RenderError(
                f"could not start an off-screen renderer with MUJOCO_GL={backend!r}: {err}"
            ) from err
        try:
            self._gl.make_current()
            self._con = mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_100)
        except Exception as err:
            self._gl.free()
            raise RenderError(
                f"could not start an off-screen renderer with MUJOCO_GL={backend!r}: {err}"
            ) from err
        self._closed = False
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, self._con)
        self._con.readDepthMap = mujoco.mjtDepthMap.mjDEPTH_ZEROFAR
        self._scene = mujoco.MjvScene(model, maxgeom=model.ngeom + 100)
        flag = mujoco.mjtRndFlag
        self._flat = {flag.mjRND_SEGMENT: 1, flag.mjRND_SKYBOX: 0, flag.mjRND_REFLECTION: 0}
        matid = model.geom_matid
        alpha = np.where(matid >= 0, model.mat_rgba[np.maximum(matid, 0), 3], model.geom_rgba[:, 3])
        self._transparent = alpha < 1.0
        self._option = mujoco.MjvOption()
        self._perturb = mujoco.MjvPerturb()
        self._cam = mujoco.MjvCamera()
        self._cam.type = mujoco.mjtCamera.mjCAMERA_FIXED
        self._cam.fixedcamid = self._cam_id
        self._rect = mujoco.MjrRect(0, 0, width, height)
        self._rgb = np.empty((height, width, 3), dtype=np.uint8)
        self._zbuf = np.empty((height, width), dtype=np.float32)
        # Reversed-Z depth buffer → metric depth, as mujoco.Renderer does it.
        extent = float(model.stat.extent)
        near = np.float32(model.vis.map.znear * extent)
        far = np.float32(model.vis.map.zfar * extent)
        c_coef = -(far + near) / (far - near)
        d_coef = -(np.float32(2.0) * far * near) / (far - near)
        self._c_coef = float(np.float32(-0.5) * c_coef - np.float32(0.5))
        self._d_coef = float(np.float32(-0.5) * d_coef)

    def _cull_static(self, above_m: float) -> None:
        """Precompute, for the static geoms (the world body's), which lie wholly above
        `above_m` and each one's horizontal centre and bounding radius [m]."""
        m, d = self._model, self._data
        static = m.geom_bodyid == 0
        rot = d.geom_xmat.reshape(-1, 3, 3)
        aabb = m.geom_aabb.reshape(-1, 6)
        centre = d.geom_xpos + np.einsum("gij,gj->gi", rot, aabb[:, :3])
        half = np.einsum("gij,gj->gi", np.abs(rot), aabb[:, 3:])
        self._high = static & (centre[:, 2] - half[:, 2] > above_m)
        self._static = static & (m.geom_type != self._mujoco.mjtGeom.mjGEOM_PLANE)
        self._centre_xy = centre[:, :2]
        self._reach_m = np.hypot(half[:, 0], half[:, 1])
        # A point seen in a corner pixel is this many times farther than its optical depth:
        # nearer than this times the depth range, a geom may still be in range.
        i = self.intrinsics
        corner = math.hypot(1.0, i.width / 2.0 / i.fx, i.height / 2.0 / i.fy)
        self._cull_range_m = self.depth_range_m[1] * corner

    def _apply_optics(self) -> None:
        self._model.cam_fovy[self._cam_id] = self._fovy_deg
        self._model.cam_pos[self._cam_id] = self._cam_pos
        self._model.cam_quat[self._cam_id] = self._cam_quat

    def set_pose(self, pose_map: Pose2D) -> None:
        """Put the robot's base at `pose_map` (map frame [m, rad])."""
        half = pose_map.yaw_rad / 2.0
        self._data.mocap_pos[self._mocap_id] = (pose_map.x_m, pose_map.y_m, 0.0)
        self._data.mocap_quat[self._mocap_id] = (math.cos(half), 0.0, 0.0, math.sin(half))
        # Camera poses are derived in mj_camlight, after the bodies' in mj_kinematics.
        self._mujoco.mj_kinematics(self._model, self._data)
        self._mujoco.mj_camlight(self._model, self._data)

    def _culled(self, among: np.ndarray, far_m: float) -> np.ndarray:
        """(ngeom,) bool: the geoms of `among` ((ngeom,) bool; static geoms only) whose
        bounding circle lies wholly farther than `far_m` [m] from the camera or, for a level
        camera, wholly outside the horizontal field of view (a margin of 1° kept)."""
        if not self._cull:
            return np.zeros(among.shape, dtype=bool)
        forward = -self._data.cam_xmat[self._cam_id].reshape(3, 3)[:, 2]
        cam_xy = self._data.cam_xpos[self._cam_id, :2]
        return _cull_kernel(
            self._centre_xy,
            self._reach_m,
            among,
            float(cam_xy[0]),
            float(cam_xy[1]),
            math.atan2(forward[1], forward[0]),
            self._half_hfov_rad + math.radians(1.0),
            far_m,
            abs(self.mount.pitch_rad) <= 1e-9,
        )

    def render(self, stamp_s: float = 0.0) -> RgbdFrame:
        """One RGB-D frame at the current pose, stamped `stamp_s` [s]."""
        self._draw(self._culled(self._static, math.inf))
        self._mujoco.mjr_readPixels(self._rgb, self._zbuf, self._rect, self._con)
        # GL rows run bottom-up.
        rgb = np.ascontiguousarray(self._rgb[::-1])
        return RgbdFrame(rgb, self._depth(), self.intrinsics, self.mount, float(stamp_s))

    def render_depth(self, stamp_s: float = 0.0) -> DepthFrame:
        """A depth-only frame at the current pose, stamped `stamp_s` [s], drawn without the
        geoms that cannot change it (module docstring)."""
        hidden = self._transparent.copy()
        if self._cull:
            hidden |= self._high
        hidden |= self._culled(self._static & ~hidden, self._cull_range_m)
        flags = self._scene.flags
        lit = {f: int(flags[f]) for f in self._flat}
        for f, value in self._flat.items():
            flags[f] = value
        try:
            self._draw(hidden)
        finally:
            for f, value in lit.items():
                flags[f] = value
        self._mujoco.mjr_readPixels(None, self._zbuf, self._rect, self._con)
        return DepthFrame(
            self._depth(), self.intrinsics, self.mount, float(stamp_s), self.exact_below_m
        )

    def _draw(self, hidden: np.ndarray | None = None) -> None:
        """Render the scene, leaving out the geoms where `hidden` (ngeom,) bool is True; the
        model's geom groups are put back at once, since other cameras share the model."""
        if self._closed:
            raise RenderError("the camera was closed")
        if threading.get_ident() != self._thread:
            raise RenderError("a renderer must be used from the thread that created it")
        mujoco = self._mujoco
        self._gl.make_current()
        self._apply_optics()
        mujoco.mj_camlight(self._model, self._data)
        groups = self._model.geom_group.copy()
        if hidden is not None:
            self._model.geom_group[hidden] = _HIDDEN_GROUP
        try:
            mujoco.mjv_updateScene(
                self._model,
                self._data,
                self._option,
                self._perturb,
                self._cam,
                mujoco.mjtCatBit.mjCAT_ALL,
                self._scene,
            )
        finally:
            self._model.geom_group[:] = groups
        mujoco.mjr_render(self._rect, self._scene, self._con)

    def _depth(self) -> np.ndarray:
        """Metric depth [m] from the depth buffer, noise added, 0 outside the range."""
        # GL rows run bottom-up.
        depth = (self._d_coef / (self._zbuf[::-1].astype(np.float64) + self._c_coef)).astype(
            np.float32
        )
        if self._noise is not None and self._rng is not None:
            depth += (self._rng.standard_normal(depth.shape) * self._noise.sigma_m(depth)).astype(
                np.float32
            )
        lo, hi = self.depth_range_m
        depth[(depth < lo) | (depth > hi) | ~np.isfinite(depth)] = 0.0
        return depth

    def close(self) -> None:
        """Free the GL context (idempotent)."""
        if not self._closed:
            self._con.free()
            self._gl.free()
            self._closed = True

    def __enter__(self) -> RgbdCamera:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()


@numba.njit(cache=True)
def _cull_kernel(
    centre_xy: np.ndarray,
    reach_m: np.ndarray,
    among: np.ndarray,
    cam_x: float,
    cam_y: float,
    heading: float,
    half_view: float,
    far_m: float,
    level: bool,
) -> np.ndarray:  # pragma: no cover - compiled
    """(G,) bool: geoms of `among` (G,) whose circle (centre (G, 2) [m], radius (G,) [m])
    lies wholly beyond `far_m` [m] from the camera at (cam_x, cam_y) [m] or, when `level`,
    wholly more than `half_view` [rad] off its heading [rad]."""
    out = np.zeros(among.size, dtype=np.bool_)
    for g in range(among.size):
        if not among[g]:
            continue
        dx, dy = centre_xy[g, 0] - cam_x, centre_xy[g, 1] - cam_y
        dist = math.hypot(dx, dy)
        reach = reach_m[g]
        if dist - reach > far_m:
            out[g] = True
        elif level and dist > reach:
            bearing = math.atan2(dy, dx) - heading
            off_axis = abs(math.atan2(math.sin(bearing), math.cos(bearing)))
            out[g] = off_axis > half_view + math.asin(min(reach / dist, 1.0))
    return out
