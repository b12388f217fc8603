"""The backend contract: what the servo loop, the goal teaching and the frame sinks use.

A backend owns a camera that looks at one planar target. The loop calls
:meth:`Backend.observe` and :meth:`Backend.step` each period and :meth:`Backend.record`
for backend-specific series; the goal is taught by :meth:`Backend.reset` to the goal
placement and an :meth:`observe` without noise.

A :class:`BackendPlan` is everything needed to build one backend, resolved and checked
once by :func:`legvs.runs.build.prepare`: its class reads the backend's own settings from
the scenario (:meth:`BackendPlan.settings_of`) and resolves the goal and start placements
(:meth:`BackendPlan.resolve`; for the arm: the inverse kinematics of both poses).
:data:`BACKENDS` maps a scenario's ``backend`` to its plan class, imported on first use;
plans build their backend only when a run starts, so validating a scenario never loads a
simulator it does not need.
"""

from __future__ import annotations

import importlib
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar

from legvs.errors import InputError, LegvsError

if TYPE_CHECKING:
    import numpy as np
    import numpy.typing as npt
    import pinocchio as pin

    from legvs.camera.intrinsics import Intrinsics
    from legvs.sim.models import World
    from legvs.sim.observation import Observation


class Backend(ABC):
    """A simulated (or real) camera in front of a planar target.

    Attributes:
        intrinsics: The camera's intrinsics (normalized <-> pixel coordinates).
        last_frame: ``(H, W, 3)`` RGB frame of the latest :meth:`observe`, or None for a
            backend that renders nothing.
        goal_xy: Image points at the desired pose, set when the goal is taught (display).

    Whether a run ended at the goal is decided for every backend alike, from the loop's
    goal tolerance (:func:`legvs.loop.status.goal_tolerance`, ``control.goal_*_tol``).
    """

    intrinsics: Intrinsics
    last_frame: np.ndarray | None = None
    goal_xy: np.ndarray | None = None

    @property
    @abstractmethod
    def T_wc(self) -> pin.SE3:
        """The camera's true pose in the world (vision frame)."""

    @abstractmethod
    def reset(self, placement: Any) -> None:
        """Put the camera at rest at a placement resolved by the backend's plan."""

    @abstractmethod
    def observe(self, noisy: bool = True) -> Observation:
        """What the camera sees now (noise as configured unless ``noisy`` is False).

        Raises:
            TargetLost: when the target is not fully seen.
        """

    @abstractmethod
    def step(self, v_c: npt.ArrayLike, dt: float) -> None:
        """Apply the camera twist ``v_c`` [m/s, rad/s] during ``dt`` [s]."""

    def goal_poses(self, T_wc_star: pin.SE3) -> np.ndarray:
        """``(G, 4, 4)`` the goal pose and the poses that see the same image (a target with a
        rotational symmetry, :func:`legvs.targets.poses.equivalent_goals`), world frame."""
        return T_wc_star.homogeneous[None].copy()

    def record(self) -> dict[str, np.ndarray]:
        """Backend-specific values recorded each iteration (e.g. joint positions)."""
        return {}

    def render(self, view: str) -> np.ndarray:
        """``(H, W, 3)`` RGB frame from a named scene camera (videos)."""
        raise LegvsError(f"{type(self).__name__}: renders no view {view!r}")

    def close(self) -> None:  # noqa: B027  (optional: most backends hold nothing)
        """Release what the backend holds (renderers, windows)."""


@dataclass(frozen=True)
class BackendPlan(ABC):
    """Everything to build a backend, resolved once.

    Attributes:
        goal: The backend's placement at the desired pose (for :meth:`Backend.reset`).
        start: Its placement at the start.
        world: Camera, target and noise (:class:`legvs.sim.models.World`).
        settings: Backend-specific settings given to its planner (None if it has none).
    Properties: ``joint_limits``: ``(lower, upper)`` [rad] of an arm, else None (plots).
    """

    goal: Any
    start: Any
    world: World
    settings: Any

    #: True when the backend renders frames of a drawn scene: a centred pinhole camera
    #: (``camera.resolution``, ``camera.fovy_deg``) over a plate sized to the views
    #: (``target.plate_margin``), videos and the viewer.
    renders: ClassVar[bool] = False
    #: True when a run may start from joint angles (``start.joints``), not only a pose.
    joint_starts: ClassVar[bool] = False

    @property
    def joint_limits(self) -> tuple[np.ndarray, np.ndarray] | None:
        return None

    @classmethod
    def settings_of(cls, scenario: Any) -> Any:
        """The backend's own settings, read from the scenario sections it uses (default:
        none).

        Args:
            scenario: A :class:`legvs.scenario.spec.Scenario`.

        Raises:
            InputError: naming the key of a setting the backend refuses.
        """
        return None

    @classmethod
    @abstractmethod
    def resolve(cls, world: World, T_oc_star: pin.SE3, start: Any, settings: Any) -> BackendPlan:
        """The plan of a run: its goal and start placements, resolved and checked once.

        Args:
            world: Camera, target and noise.
            T_oc_star: Desired camera pose in the target frame.
            start: Start camera pose in the target frame, or joint angles [rad] for a
                backend with :attr:`joint_starts`.
            settings: :meth:`settings_of`'s.

        Raises:
            InputError: naming the key (``desired.pose``, ``start.joints``, ...).
        """

    @abstractmethod
    def build(self, order: int) -> Backend:
        """A fresh backend producing moment tables of ``order``."""


#: Backend name -> ``"module:Class"`` of its :class:`BackendPlan` (imported on first use).
BACKENDS: dict[str, str] = {
    "kinematic": "legvs.sim.kinematic:KinematicPlan",
    "mujoco": "legvs.sim.arm:ArmPlan",
}


def backend_plan(name: str) -> type[BackendPlan]:
    """The plan class of backend ``name`` (imports its module)."""
    if name not in BACKENDS:
        raise InputError(f"backend: expected one of {sorted(BACKENDS)}, got {name!r}")
    module, cls = BACKENDS[name].split(":")
    return getattr(importlib.import_module(module), cls)
