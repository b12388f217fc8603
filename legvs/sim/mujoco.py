"""The eye-in-hand backend: render -> segment -> moments; twist -> joint velocities -> physics.

One :class:`EyeInHand` owns the MuJoCo data and one off-screen renderer (created once and
reused). Each control period it

* :meth:`observe`: renders the hand camera, segments the target (:mod:`legvs.vision.segment`) and
  returns its moments, with the plane parameters ``(A, B, C)`` from the simulated poses.
  A dense target is tracked in a region of interest: after a full frame, only the
  previous window, grown by a margin, is rendered (:func:`render_window`,
  the same pixels as the full frame's crop), with a full frame again whenever the
  target leaves it (:meth:`EyeInHand.observe`);
* :meth:`step`: maps the camera twist to joint velocities
  (:meth:`legvs.robot.arm.Arm.joint_velocities`) and either simulates the arm's dynamics
  for the period (``dynamic``: velocity actuators, gravity compensated, ``dt / timestep``
  physics steps) or integrates ``q`` exactly (``kinematic``: ``q += q_dot dt``, then
  ``mj_forward``).
"""

from __future__ import annotations

import dataclasses
import itertools
from functools import lru_cache

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from legvs.core.geometry import plane_parameters
from legvs.core.mj import mujoco
from legvs.errors import TargetLost, expect
from legvs.robot.arm import Arm
from legvs.robot.assets import RobotDescription
from legvs.sim.base import Backend
from legvs.sim.models import MODES, ArmDynamics, CameraModel, TargetModel
from legvs.sim.observation import Observation
from legvs.sim.scene import Scene, build_arm_scene, camera_pose
from legvs.targets.poses import equivalent_goals
from legvs.vision.dense import BLUR_PX
from legvs.vision.segment import Detection, VisionConfig, area_resize

#: Growth of the tracked window on each side [pixel], for the target's motion in a period
#: (plus ``ROI_GROWTH`` of its size, for motions toward the target).
ROI_MARGIN_PX = 8
ROI_GROWTH = 0.0625
#: Width of the region of interest's inner border band that must be plate [pixel]: the
#: reach of the dark test's box blur plus one pixel (:func:`legvs.vision.dense.dense_moments`).
ROI_BAND_PX = BLUR_PX // 2 + 1

Window = tuple[int, int, int, int]


@lru_cache(maxsize=8)
def _permutations(n: int) -> np.ndarray:
    return np.array(list(itertools.permutations(range(n))), dtype=int)


def one_blas_thread() -> None:
    """Run BLAS on one thread in this process from now on. Between two of its calls an
    idle BLAS worker thread spins for a while on a core that the software renderer's
    threads need: a scene's 640x480 loop ran at 91 it/s with two BLAS threads and 119 with
    one (``python scripts/bench.py``), and a frame's moment sums are too small to gain from
    a second thread."""
    from threadpoolctl import threadpool_limits

    threadpool_limits(1, user_api="blas")


def render_window(renderer: mujoco.Renderer, window: Window) -> np.ndarray:
    """Render only columns ``[x0, x1)`` and rows ``[y0, y1)`` of the renderer's frame.

    Call after ``renderer.update_scene``. For the full ``W x H`` frame OpenGL's frustum
    spans ``[l, r] x [b, t]`` on the near plane, pixel ``(x, y)`` (row 0 on top) covering
    ``l + (r - l) [x, x + 1] / W`` and ``t - (t - b) [y, y + 1] / H``. The sub-frustum

        l' = l + (r - l) x0 / W,   r' = l + (r - l) x1 / W,
        t' = t - (t - b) y0 / H,   b' = t - (t - b) y1 / H

    on a ``(x1 - x0) x (y1 - y0)`` viewport (off-axis: MuJoCo's ``frustum_center =
    (l' + r') / 2`` and ``frustum_width = (r' - l') / 2``, a half-width) samples the scene at
    the same points as the full frame, so the result equals the full frame's crop up to
    the float32 rounding of the projection (measured: at most 1 grey level on 0 to 1.3e-4
    of the pixels, ``tests/sim/test_mujoco_roi.py``).

    Args:
        renderer: The renderer, its scene updated.
        window: ``(x0, y0, x1, y1)`` in the renderer's pixels.

    Returns:
        ``(y1 - y0, x1 - x0, 3)`` uint8 RGB.
    """
    x0, y0, x1, y1 = window
    W, H = renderer.width, renderer.height
    for i in range(2):  # both eyes: mjr_render draws a mono frame from their average
        cam = renderer.scene.camera[i]
        # frustum_width 0: MuJoCo sizes the width from the viewport's aspect ratio
        half = cam.frustum_width or 0.5 * W / H * (cam.frustum_top - cam.frustum_bottom)
        left, top = cam.frustum_center - half, cam.frustum_top
        sx, sy = 2.0 * half / W, (top - cam.frustum_bottom) / H
        cam.frustum_center = left + 0.5 * (x0 + x1) * sx
        cam.frustum_width = 0.5 * (x1 - x0) * sx
        cam.frustum_top = top - y0 * sy
        cam.frustum_bottom = top - y1 * sy
    # Renderer.render reads its viewport from these (no public way to render a smaller one)
    saved = renderer._rect, renderer._width, renderer._height
    renderer._rect = mujoco.MjrRect(0, 0, x1 - x0, y1 - y0)
    renderer._width, renderer._height = x1 - x0, y1 - y0
    try:
        return renderer.render()
    finally:
        renderer._rect, renderer._width, renderer._height = saved


def _band_white(
    rgb: np.ndarray, inner: tuple[bool, bool, bool, bool], band: int, level: float
) -> float | None:
    """The white of a region of interest's inner border band, or None if it holds a dark pixel.

    Args:
        rgb: ``(h, w, 3)`` the rendered region of interest.
        inner: For the left, top, right and bottom sides: whether the side lies inside the
            full frame (a side on the frame's border is the frame's own border).
        band: Width of the band [rendered pixel].
        level: A pixel is dark below ``(1 - level)`` of the band's median.
    """
    g = rgb[..., 0]  # grey scenes: R = G = B
    left, top, right, bottom = inner
    bands = ((g[:, :band], left), (g[:band], top), (g[:, -band:], right), (g[-band:], bottom))
    sides = [b.ravel() for b, use in bands if use]
    if not sides:
        return None
    ring = np.concatenate(sides)
    white = float(np.median(ring))
    return white if ring.min() >= (1.0 - level) * white else None


class EyeInHand(Backend):
    """A camera on an arm's tool, looking at a planar target.

    Args:
        scene: The compiled scene (:func:`legvs.sim.scene.build_scene`).
        arm: Pinocchio model of the same arm (``T_w_base`` = the scene's mount).
        camera: Resolution, field of view, hand-eye transform.
        target: The target and its pose.
        order: Order of the moment tables produced by :meth:`observe`.
        vision: Segmentation and noise settings.
        mode: ``dynamic`` (actuated physics) or ``kinematic``.
        seed: Seed of the image noise.
        roi: Track a dense target in a region of interest (:meth:`observe`); False renders
            every frame in full.
    """

    def __init__(
        self,
        scene: Scene,
        arm: Arm,
        camera: CameraModel,
        target: TargetModel,
        order: int,
        vision: VisionConfig | None = None,
        mode: str = "dynamic",
        seed: int = 0,
        roi: bool = False,
    ) -> None:
        expect(mode in MODES, "robot.mode", f"one of {MODES}", mode)
        self.scene = scene
        self.arm = arm
        self.camera = camera
        self.target = target
        self.order = order
        self.vision = vision or VisionConfig()
        self.mode = mode
        self.intrinsics = camera.intrinsics
        self.data = mujoco.MjData(scene.model)
        k = camera.supersample
        self.renderer = mujoco.Renderer(scene.model, camera.height * k, camera.width * k)
        one_blas_thread()
        self._rng = np.random.default_rng(seed)
        self._last_uv: np.ndarray | None = None
        self._last_q_dot = np.zeros(len(scene.joint_names))
        self._frame: np.ndarray | None = None  # the latest observe()'s render, as rendered
        self.roi = roi and target.target.dense
        self._roi: Window | None = None  # where to render the next frame (None: in full)
        self._frame_qpos: np.ndarray | None = None  # the state of a region-of-interest frame
        self._scratch: mujoco.MjData | None = None  # renders last_frame of such a state
        self.full_frames = 0  # frames rendered in full by observe (first, lost, fallbacks)

    # -- state ---------------------------------------------------------------------------
    @property
    def q(self) -> np.ndarray:
        """Joint positions [rad] in the robot description's order."""
        return self.data.qpos[self.scene.qpos_adr].copy()

    @property
    def q_dot(self) -> np.ndarray:
        """Joint velocities [rad/s]."""
        return self.data.qvel[self.scene.dof_adr].copy()

    @property
    def T_wc(self) -> pin.SE3:
        """Camera pose in the world, from MuJoCo's state (vision frame)."""
        return camera_pose(self.scene, self.data)

    def reset(self, q: npt.ArrayLike) -> None:
        """Place the arm at rest at ``q`` [rad]."""
        mujoco.mj_resetData(self.scene.model, self.data)
        self.data.qpos[self.scene.qpos_adr] = np.asarray(q, dtype=float)
        mujoco.mj_forward(self.scene.model, self.data)
        self._last_uv = None
        self._last_q_dot[:] = 0.0
        self._roi = None

    # -- sensing -------------------------------------------------------------------------
    @property
    def last_frame(self) -> np.ndarray | None:  # type: ignore[override]
        """The latest :meth:`observe`'s frame at the camera's resolution (area-averaged on
        demand when supersampled: only videos and viewers ask for it)."""
        if self._frame is None:
            return None
        frame = self._frame
        if self._frame_qpos is not None:  # a region of interest: render the full view of its state
            m = self.scene.model
            d = self._scratch = self._scratch or mujoco.MjData(m)
            d.qpos[:] = self._frame_qpos
            mujoco.mj_forward(m, d)
            self.renderer.update_scene(d, camera=self.scene.camera_id)
            frame = self.renderer.render()
        return area_resize(frame, self.intrinsics)

    def render(self, view: int | str | None = None, window: Window | None = None) -> np.ndarray:
        """``(kH, kW, 3)`` uint8 RGB frame of the hand camera (or of another scene camera),
        ``k`` the camera's ``supersample``; with ``window = (u0, v0, u1, v1)`` [camera pixel]
        only its ``(k (v1 - v0), k (u1 - u0), 3)`` part (:func:`render_window`)."""
        self.renderer.update_scene(self.data, camera=self.scene.camera_id if view is None else view)
        if window is None:
            return self.renderer.render()
        k = self.camera.supersample
        return render_window(self.renderer, tuple(k * c for c in window))  # type: ignore[arg-type]

    def _config(self, noisy: bool) -> VisionConfig:
        """The vision settings, without noise unless ``noisy``."""
        if noisy:
            return self.vision
        return dataclasses.replace(
            self.vision, frame_noise=0.0, centroid_noise_px=0.0, lighting=(1.0, 0.0)
        )

    def detect(self, rgb: np.ndarray, noisy: bool = True) -> Detection:
        """Segment the target in ``rgb`` (noise as configured unless ``noisy`` is False)."""
        return self.target.target.measure(
            rgb, self.intrinsics, self.order, self._config(noisy), self._rng
        )

    def observe(self, noisy: bool = True) -> Observation:
        """Render, segment, and return the moments and the (simulated) plane parameters.

        A dense target is measured in the region of interest of the previous frame when it
        lies inside (:meth:`_observe_roi`), else in a full frame (the first after
        :meth:`reset`, and whenever the target leaves the region); the next region is the
        window found (:class:`legvs.vision.dense.DenseDetection`) grown on each side by
        :data:`ROI_MARGIN_PX` plus :data:`ROI_GROWTH` of its width or height, within the
        frame.

        Raises:
            TargetLost: as the target's measurement of the full frame.
        """
        found = self._observe_roi(noisy) if self.roi and self._roi is not None else None
        if found is None:
            frame = self._frame = self.render()  # measured as rendered (supersampled or not)
            self._frame_qpos = None
            self.full_frames += 1
            det = self.detect(frame, noisy)
            found = det, self._window_of(det.mask, 0, 0) if self.roi else None
        det, window = found
        if window is not None:
            self._roi = self._grow(window)
        T_co = self.T_wc.actInv(self.target.T_wo)
        xy = self._consistent_order(det.uv, det.xy)
        return Observation(xy, plane_parameters(T_co), det.moments)

    @property
    def next_window(self) -> Window | None:
        """``(u0, v0, u1, v1)`` [camera pixel] the region the next :meth:`observe` renders
        first, or None for a full frame."""
        return self._roi

    def _observe_roi(self, noisy: bool) -> tuple[Detection, Window | None] | None:
        """The target measured in the region of interest ``self._roi``, with its window in
        the full frame; None when it may not lie inside (then the full frame decides).

        The region's measurement equals the full frame's when the target is inside: its
        pixels are the full frame's crop (:func:`render_window`), and its inner border band
        (:data:`ROI_BAND_PX`) holds no dark pixel, so no dark component is cut by the
        region (the measurement would drop it) and the blurred dark test agrees with the
        full frame's inside; the band's white is the dark test's plate white (the target
        may fill most of the region, whose median the test would otherwise take); a window
        reaching the region's border raises ``TargetLost``.
        Only dark things wholly outside the region are not seen (the full frame would join
        them to the window).
        """
        from legvs.vision.dense import DenseConfig  # dense targets only

        x0, y0, x1, y1 = roi = self._roi  # type: ignore[misc]
        frame = self.render(window=roi)
        k = self.camera.supersample
        W, H = self.intrinsics.width, self.intrinsics.height
        inner = (x0 > 0, y0 > 0, x1 < W, y1 < H)
        white = _band_white(frame, inner, ROI_BAND_PX * k, DenseConfig().detect_level)
        if white is None:
            return None
        crop = self.intrinsics.crop(x0, y0, x1, y1)
        try:
            det = self.target.target.measure(  # type: ignore[call-arg]
                frame, crop, self.order, self._config(noisy), self._rng, white0=white
            )
        except TargetLost:
            return None
        self._frame, self._frame_qpos = frame, self.data.qpos.copy()
        # uv in the full frame (the mask stays the region's: only the window is read from it)
        det = dataclasses.replace(det, uv=det.uv + np.array([x0, y0]))
        return det, self._window_of(det.mask, x0, y0)

    @staticmethod
    def _window_of(mask: np.ndarray, x0: int, y0: int) -> Window:
        """``(u0, v0, u1, v1)`` the bounding box of ``mask``, offset by ``(x0, y0)``."""
        rows, cols = np.flatnonzero(mask.any(axis=1)), np.flatnonzero(mask.any(axis=0))
        return x0 + int(cols[0]), y0 + int(rows[0]), x0 + int(cols[-1]) + 1, y0 + int(rows[-1]) + 1

    def _grow(self, window: Window) -> Window | None:
        """The region of interest of the next frame around ``window``; None for the full frame."""
        u0, v0, u1, v1 = window
        gu = ROI_MARGIN_PX + int(ROI_GROWTH * (u1 - u0))
        gv = ROI_MARGIN_PX + int(ROI_GROWTH * (v1 - v0))
        W, H = self.intrinsics.width, self.intrinsics.height
        roi = max(0, u0 - gu), max(0, v0 - gv), min(W, u1 + gu), min(H, v1 + gv)
        return None if roi == (0, 0, W, H) else roi

    def _consistent_order(self, uv: np.ndarray, xy: np.ndarray) -> np.ndarray:
        """Order the image points like the previous frame's (for image trajectories only)."""
        if self._last_uv is None or len(uv) > 8 or len(uv) != len(self._last_uv):
            self._last_uv = uv
            return xy
        perms = _permutations(len(uv))  # (n!, n): every assignment, scored at once
        cost = ((uv[perms] - self._last_uv) ** 2).sum(axis=(1, 2))
        best = perms[int(np.argmin(cost))]
        self._last_uv = uv[best]
        return xy[best]

    # -- acting --------------------------------------------------------------------------
    def step(self, v_c: npt.ArrayLike, dt: float) -> None:
        """Realize the camera twist ``v_c`` [m/s, rad/s] during ``dt`` [s]."""
        m, d = self.scene.model, self.data
        cmd = self.arm.joint_velocities(self.q, v_c, dt)
        self._last_q_dot = cmd.q_dot
        if self.mode == "kinematic":
            d.qpos[self.scene.qpos_adr] += cmd.q_dot * dt
            d.qvel[self.scene.dof_adr] = cmd.q_dot
            mujoco.mj_forward(m, d)
            return
        d.ctrl[self.scene.actuator_ids] = cmd.q_dot
        n_sub = max(1, round(dt / m.opt.timestep))
        mujoco.mj_step(m, d, nstep=n_sub)
        mujoco.mj_forward(m, d)  # camera pose and sensors at the new state, for rendering

    def goal_poses(self, T_wc_star: pin.SE3) -> np.ndarray:
        t = self.target.target
        return equivalent_goals(T_wc_star, t.points, self.target.T_wo, t.symmetry_order())

    def record(self) -> dict[str, np.ndarray]:
        """Per-iteration extras for the trajectory: joint positions, velocities, commands."""
        return {"q": self.q, "q_dot": self.q_dot, "q_dot_cmd": self._last_q_dot.copy()}

    def close(self) -> None:
        """Free the renderer's OpenGL context."""
        self.renderer.close()


def make_eye_in_hand(
    robot: RobotDescription,
    camera: CameraModel,
    target: TargetModel,
    order: int,
    dynamics: ArmDynamics | None = None,
    vision: VisionConfig | None = None,
    mode: str = "dynamic",
    seed: int = 0,
    roi: bool = False,
) -> EyeInHand:
    """Build the scene and the matching Pinocchio arm, and return the backend."""
    scene, arm = build_arm_scene(robot, camera, target, dynamics)
    return EyeInHand(scene, arm, camera, target, order, vision, mode, seed, roi)
