"""The arm's kinematics (Pinocchio): camera pose, camera Jacobian, twist -> joint velocities, IK.

The camera frame ``c`` (vision convention) is the robot's tool frame composed with the
hand-eye transform ``T_tool_c``. Its twist in its own frame is ``v_c = J_c(q) q_dot`` with
``J_c`` Pinocchio's frame Jacobian in the ``LOCAL`` frame. The servo twist is turned into
joint velocities by damped least squares, ``q_dot = (J_c^T J_c + mu^2 I)^-1 J_c^T v_c``, with
joints that would cross a position limit during the period frozen and the whole vector
scaled to respect the velocity limits (its direction is kept).

Reference: Siciliano, Sciavicco, Villani & Oriolo, *Robotics: Modelling, Planning and
Control*, Springer 2009, ch. 3 (differential kinematics, damped least squares).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from legvs.core.linalg import damped_solve
from legvs.errors import UnreachableError, expect
from legvs.robot.assets import RobotDescription

CAMERA_FRAME = "legvs_camera"


@dataclass(frozen=True)
class JointCommand:
    """Joint velocities for one control period.

    Attributes:
        q_dot: ``(nv,)`` joint velocities [rad/s].
        scale: Factor applied to respect the velocity limits (1: none).
        frozen: ``(nv,)`` True for joints stopped at a position limit.
    """

    q_dot: np.ndarray
    scale: float
    frozen: np.ndarray


class Arm:
    """A fixed-base arm from a URDF with a camera on its tool frame.

    Args:
        description: Which URDF and tool frame.
        T_tool_c: Hand-eye transform: camera (vision frame) in the tool frame.
        T_w_base: Pose of the URDF's root in the world (the scene's mount point).
        damping: ``mu`` of the damped least-squares inverse of ``J_c``.
        limit_margin: Distance kept from the position limits [rad].
    """

    def __init__(
        self,
        description: RobotDescription,
        T_tool_c: pin.SE3,
        T_w_base: pin.SE3 | None = None,
        damping: float = 1e-3,
        limit_margin: float = 1e-3,
    ) -> None:
        self.description = description
        full = pin.buildModelFromUrdf(str(description.urdf_path))
        expect(
            full.existFrame(description.tool_frame),
            "robot.tool_frame",
            f"a frame of {description.urdf}",
            description.tool_frame,
        )
        # Keep the tool's kinematic chain; lock every other joint (fingers...) at neutral.
        chain = set(full.supports[full.frames[full.getFrameId(description.tool_frame)].parentJoint])
        locked = [j for j in range(1, full.njoints) if j not in chain]
        self.model = pin.buildReducedModel(full, locked, pin.neutral(full)) if locked else full
        tool = self.model.getFrameId(description.tool_frame)
        parent = self.model.frames[tool]
        self.camera_frame = self.model.addFrame(
            pin.Frame(
                CAMERA_FRAME,
                parent.parentJoint,
                tool,
                parent.placement * T_tool_c,
                pin.FrameType.OP_FRAME,
            )
        )
        self.data = self.model.createData()
        self.T_w_base = pin.SE3.Identity() if T_w_base is None else T_w_base
        self.T_tool_c = T_tool_c
        self.damping = damping
        self.limit_margin = limit_margin
        q_home = description.q_home
        if q_home is None:
            q_home = tuple((self.model.lowerPositionLimit + self.model.upperPositionLimit) / 2)
        expect(
            len(q_home) == self.model.nq,
            "robot.q_home",
            f"{self.model.nq} joint angles",
            q_home,
        )
        self.q_home = np.array(q_home, dtype=float)
        kv = description.kv or tuple(2.0 * self.model.effortLimit)
        expect(len(kv) == self.model.nv, "robot.kv", f"{self.model.nv} gains", kv)
        self.kv = np.array(kv, dtype=float)

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Names of the actuated joints, in configuration order."""
        return tuple(self.model.names[1:])

    @property
    def lower(self) -> np.ndarray:
        """Lower position limits [rad]."""
        return self.model.lowerPositionLimit.copy()

    @property
    def upper(self) -> np.ndarray:
        """Upper position limits [rad]."""
        return self.model.upperPositionLimit.copy()

    @property
    def velocity_limit(self) -> np.ndarray:
        """Joint speed limits [rad/s]."""
        return self.model.velocityLimit.copy()

    def camera_pose(self, q: npt.ArrayLike) -> pin.SE3:
        """``T_wc(q)``: the camera (vision frame) in the world."""
        pin.framesForwardKinematics(self.model, self.data, np.asarray(q, dtype=float))
        return self.T_w_base * self.data.oMf[self.camera_frame]

    def camera_jacobian(self, q: npt.ArrayLike) -> np.ndarray:
        """``J_c(q)``, ``(6, nv)``: ``v_c = J_c q_dot`` with ``v_c`` in the camera frame."""
        return pin.computeFrameJacobian(
            self.model, self.data, np.asarray(q, dtype=float), self.camera_frame, pin.LOCAL
        )

    def joint_velocities(self, q: npt.ArrayLike, v_c: npt.ArrayLike, dt: float) -> JointCommand:
        """Joint velocities realizing the camera twist ``v_c`` [m/s, rad/s] over ``dt`` [s].

        A joint that would pass within ``limit_margin`` of a position limit during the
        period (moving towards it) is frozen and the others re-solved; the result is then
        scaled down, direction kept, to respect every velocity limit.
        """
        q = np.asarray(q, dtype=float)
        v = np.asarray(v_c, dtype=float)
        J = self.camera_jacobian(q)
        lo, hi = self.lower + self.limit_margin, self.upper - self.limit_margin
        frozen = np.zeros(self.model.nv, dtype=bool)
        q_dot = damped_solve(J, v, self.damping)
        for _ in range(self.model.nv):
            q_next = q + q_dot * dt
            hits = ((q_next > hi) & (q_dot > 0)) | ((q_next < lo) & (q_dot < 0))
            if not hits.any():
                break
            frozen |= hits
            J_free = np.where(frozen, 0.0, J)
            q_dot = np.where(frozen, 0.0, damped_solve(J_free, v, self.damping))
        ratio = np.abs(q_dot) / self.velocity_limit
        scale = 1.0 / float(ratio.max()) if ratio.max() > 1.0 else 1.0
        return JointCommand(q_dot * scale, scale, frozen)

    def within_limits(self, q: npt.ArrayLike, tol: float = 0.0) -> bool:
        """True when ``q`` is inside the position limits (to ``tol`` [rad])."""
        q = np.asarray(q, dtype=float)
        return bool(np.all(q >= self.lower - tol) and np.all(q <= self.upper + tol))

    def inverse_kinematics(
        self,
        T_wc: pin.SE3,
        seeds: Sequence[npt.ArrayLike] | None = None,
        tol: float = 1e-10,
        max_iterations: int = 200,
        damping: float = 1e-6,
        max_step: float = 0.2,
    ) -> np.ndarray:
        """Joint angles placing the camera at ``T_wc`` (damped Newton on the SE(3) error).

        Each seed (default: ``q_home``, then 8 seeded random configurations inside the
        limits) is refined by
        ``q <- q + J_e^T (J_e J_e^T + mu I)^-1 (-e)`` with ``e = log6(T_wc^-1 T_wc(q))`` and
        ``J_e = Jlog6 J_c`` (steps bounded by ``max_step`` [rad]); the first solution inside
        the joint limits is returned, its angles wrapped to the representative closest to the
        seed.

        Raises:
            UnreachableError: if no seed converges inside the limits.
        """
        if seeds is None:
            rng = np.random.default_rng(0)
            seeds = [self.q_home, *(rng.uniform(self.lower, self.upper) for _ in range(8))]
        seeds = list(seeds)
        best = np.inf
        for seed in seeds:
            q = np.asarray(seed, dtype=float).copy()
            for _ in range(max_iterations):
                T_err = T_wc.actInv(self.camera_pose(q))  # current camera in the goal's frame
                e = pin.log6(T_err).vector
                err = float(np.linalg.norm(e))
                if err < tol:
                    break
                J = pin.Jlog6(T_err) @ self.camera_jacobian(q)
                dq = J.T @ np.linalg.solve(J @ J.T + damping * np.eye(6), e)
                # Bounded steps keep Newton near the seed's branch (elbow up, wrist down).
                q = q - dq * min(1.0, max_step / max(float(np.abs(dq).max()), 1e-300))
            best = min(best, err)
            if err < max(tol, 1e-9):
                q = q - 2 * np.pi * np.round((q - np.asarray(seed)) / (2 * np.pi))
                if self.within_limits(q):
                    return q
        raise UnreachableError(
            "pose: expected a camera pose the robot can reach inside its joint limits, got "
            f"translation {np.round(T_wc.translation, 4).tolist()} m (best residual "
            f"{best:.2e} from {len(seeds)} seed(s))"
        )
