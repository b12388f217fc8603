"""The eye-in-hand backend: render -> segment -> moments; twist -> joint velocities -> physics.

One :class:`EyeInHand` owns the MuJoCo data and one off-screen renderer (created once and
reused). Each control period it

* :meth:`observe`: renders the hand camera, segments the target (:mod:`legvs.vision`) and
  returns its moments, with the plane parameters ``(A, B, C)`` from the simulated poses;
* :meth:`step`: maps the camera twist to joint velocities (:meth:`legvs.robot.Arm.joint_velocities`)
  and either simulates the arm's dynamics for the period (``dynamic``: velocity actuators,
  gravity compensated, ``dt / timestep`` physics steps) or integrates ``q`` exactly
  (``kinematic``: ``q += q_dot dt``, then ``mj_forward``).
"""

from __future__ import annotations

import dataclasses
import itertools
from functools import lru_cache

import mujoco
import numpy as np
import numpy.typing as npt
import pinocchio as pin

from legvs.assets import RobotDescription
from legvs.errors import expect
from legvs.geometry import plane_parameters
from legvs.robot import Arm
from legvs.sim.arm import MODES
from legvs.sim.base import Backend
from legvs.sim.models import ArmDynamics, CameraModel, TargetModel
from legvs.sim.observation import Observation
from legvs.sim.scene import Scene, build_arm_scene, camera_pose
from legvs.vision import Detection, VisionConfig, area_resize


@lru_cache(maxsize=8)
def _permutations(n: int) -> np.ndarray:
    return np.array(list(itertools.permutations(range(n))), dtype=int)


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
        self._rng = np.random.default_rng(seed)
        self._last_uv: np.ndarray | None = None
        self._last_q_dot = np.zeros(len(scene.joint_names))
        self._frame: np.ndarray | None = None  # the latest observe()'s render, as rendered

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

    # -- sensing -------------------------------------------------------------------------
    @property
    def last_frame(self) -> np.ndarray | None:  # type: ignore[override]
        """The latest :meth:`observe`'s frame at the camera's resolution (area-averaged on
        demand when supersampled: only videos and viewers ask for it)."""
        if self._frame is None:
            return None
        return area_resize(self._frame, self.intrinsics)

    def render(self, view: int | str | None = None) -> np.ndarray:
        """``(kH, kW, 3)`` uint8 RGB frame of the hand camera (or of another scene camera),
        ``k`` the camera's ``supersample``."""
        self.renderer.update_scene(self.data, camera=self.scene.camera_id if view is None else view)
        return self.renderer.render()

    def detect(self, rgb: np.ndarray, noisy: bool = True) -> Detection:
        """Segment the target in ``rgb`` (noise as configured unless ``noisy`` is False)."""
        cfg = (
            self.vision
            if noisy
            else dataclasses.replace(self.vision, frame_noise=0.0, centroid_noise_px=0.0)
        )
        return self.target.target.measure(rgb, self.intrinsics, self.order, cfg, self._rng)

    def observe(self, noisy: bool = True) -> Observation:
        """Render, segment, and return the moments and the (simulated) plane parameters."""
        frame = self._frame = self.render()  # measured as rendered (supersampled or not)
        det = self.detect(frame, noisy)
        T_co = self.T_wc.actInv(self.target.T_wo)
        xy = self._consistent_order(det.uv, det.xy)
        return Observation(xy, plane_parameters(T_co), det.moments)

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
) -> EyeInHand:
    """Build the scene and the matching Pinocchio arm, and return the backend."""
    scene, arm = build_arm_scene(robot, camera, target, dynamics)
    return EyeInHand(scene, arm, camera, target, order, vision, mode, seed)
