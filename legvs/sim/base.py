"""The backend contract: what the servo loop, the goal teaching and the frame sinks use.

A backend owns a camera that looks at one planar target. The loop calls
:meth:`Backend.observe` and :meth:`Backend.step` each period and :meth:`Backend.record`
for backend-specific series; the goal is taught by :meth:`Backend.reset` to the goal
placement and an :meth:`observe` without noise.

A :class:`BackendPlan` is everything needed to build one backend, resolved and checked
once by :func:`legvs.runs.build.prepare` (for the arm: the inverse kinematics of the goal
and start poses). :data:`BACKENDS` maps a scenario's ``backend`` to the function that
plans it; plans build their backend only when a run starts, so validating a scenario
never loads a simulator it does not need.
"""

from __future__ import annotations

import importlib
from abc import ABC, abstractmethod
from collections.abc import Callable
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
        goal_tolerance: ``(translation [m], rotation [deg])`` from the goal pose within which
            a run stopped on its features is at the goal (:func:`legvs.loop.status.classify`):
            what this backend's measurement can resolve.
    """

    intrinsics: Intrinsics
    last_frame: np.ndarray | None = None
    goal_xy: np.ndarray | None = None
    #: A rendered, segmented frame resolves about 0.5 mm / 0.05 deg at the goal.
    goal_tolerance: ClassVar[tuple[float, float]] = (5e-3, 0.5)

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

    #: True when the backend renders frames (videos, viewer).
    renders: ClassVar[bool] = False

    @property
    def joint_limits(self) -> tuple[np.ndarray, np.ndarray] | None:
        return None

    @abstractmethod
    def build(self, order: int) -> Backend:
        """A fresh backend producing moment tables of ``order``."""


#: Backend name -> ``"module:function"`` that plans it (imported on first use), with the
#: signature of :func:`legvs.sim.kinematic.plan`.
BACKENDS: dict[str, str] = {
    "kinematic": "legvs.sim.kinematic:plan",
    "mujoco": "legvs.sim.arm:plan",
}


def backend_planner(name: str) -> Callable[..., BackendPlan]:
    """The planning function of backend ``name`` (imports its module)."""
    if name not in BACKENDS:
        raise InputError(f"backend: expected one of {sorted(BACKENDS)}, got {name!r}")
    module, func = BACKENDS[name].split(":")
    return getattr(importlib.import_module(module), func)
