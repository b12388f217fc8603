"""Backend-neutral models of the world: the camera, the target on its plate, the arm's dynamics.

Every backend reads these; none of them needs MuJoCo (:mod:`legvs.sim.scene` turns them into
a MuJoCo scene).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from legvs.camera.intrinsics import Intrinsics
from legvs.errors import expect
from legvs.targets import Target
from legvs.targets.spec import T_WO_DEFAULT as T_WO_DEFAULT  # the default target pose

#: Arm simulation modes (``robot.mode``): ``dynamic`` (actuated physics) or ``kinematic``
#: (``q`` integrated exactly).
MODES: tuple[str, ...] = ("dynamic", "kinematic")

#: Default hand-eye transform: camera axes parallel to tool0's, 5 cm off the flange axis.
HAND_EYE_DEFAULT = pin.SE3(np.eye(3), np.array([0.0, 0.05, 0.02]))


@dataclass(frozen=True)
class CameraModel:
    """The eye-in-hand camera.

    Attributes:
        width, height: Resolution [pixel].
        fovy_deg: Vertical field of view [deg].
        T_tool_c: Hand-eye transform, the camera's vision frame in the tool frame.
        calibrated: Intrinsics from a calibration file, used instead of those of
            ``fovy_deg`` (same resolution); None for an ideal centred pinhole.
        supersample: Frames rendered this many times larger (then area-averaged by the
            measurement of dense targets).
    """

    width: int = 640
    height: int = 480
    fovy_deg: float = 75.0
    T_tool_c: pin.SE3 = field(default_factory=lambda: HAND_EYE_DEFAULT)
    calibrated: Intrinsics | None = None
    supersample: int = 1

    def __post_init__(self) -> None:
        self.intrinsics  # noqa: B018  (validates the resolution and the field of view)
        expect(
            isinstance(self.supersample, int) and 1 <= self.supersample <= 4,
            "camera.supersample",
            "an integer in 1..4",
            self.supersample,
        )
        expect(
            self.width <= 4096 and self.height <= 4096,
            "camera.resolution",
            "<= 4096 px",
            (self.width, self.height),
        )

    @property
    def intrinsics(self) -> Intrinsics:
        """Pinhole intrinsics of the images (the calibration's when given)."""
        if self.calibrated is not None:
            return self.calibrated
        return Intrinsics.from_fovy(self.width, self.height, self.fovy_deg)


@dataclass(frozen=True)
class TargetModel:
    """A planar target in the scene.

    Attributes:
        target: The target (any kind) on the plane ``z_o = 0`` [m].
        T_wo: Pose of the target frame in the world (``z_o`` into the plate).
        plate_margin: Plate border around the target's bounding box [m].
        plate_thickness: [m].
    """

    target: Target
    T_wo: pin.SE3
    plate_margin: float = 0.25
    plate_thickness: float = 0.01

    def __post_init__(self) -> None:
        expect(self.plate_margin >= 0, "target.plate_margin", "a margin >= 0 m", self.plate_margin)


@dataclass(frozen=True)
class ArmDynamics:
    """How the arm is simulated.

    Attributes:
        armature: Rotor inertia added to each joint [kg m^2].
        damping: Viscous joint damping [N m s/rad].
        gravity_compensation: Cancel gravity on the arm's bodies (as the arm's controller would).
        kv_scale: Factor on the description's velocity-servo gains ``kv``.
        timestep: Physics step [s].
    """

    armature: float = 0.1
    damping: float = 0.5
    gravity_compensation: bool = True
    kv_scale: float = 1.0
    timestep: float = 0.002

    def __post_init__(self) -> None:
        expect(self.armature >= 0, "robot.armature", "a value >= 0 kg m^2", self.armature)
        expect(self.damping >= 0, "robot.damping", "a value >= 0 N m s/rad", self.damping)
        expect(self.kv_scale > 0, "robot.kv_scale", "a positive factor", self.kv_scale)
        expect(0 < self.timestep <= 0.01, "robot.timestep", "a step in (0, 0.01] s", self.timestep)


@dataclass(frozen=True)
class NoiseModel:
    """Image noise of a backend (seeded).

    Attributes:
        pixel_sigma: Gaussian noise on image points / dot centroids [pixel].
        frame_sigma: Gaussian noise on rendered grey levels [grey levels].
        seed: Seed of every random draw.
        lighting: ``(gain, offset)`` of the grey levels of every frame of a run, not of the
            goal's [grey levels] (a lighting change, for scenes on either backend).
    """

    pixel_sigma: float = 0.0
    frame_sigma: float = 0.0
    seed: int = 0
    lighting: tuple[float, float] = (1.0, 0.0)

    def __post_init__(self) -> None:
        expect(
            self.pixel_sigma >= 0,
            "noise.pixel_sigma",
            "a standard deviation >= 0 px",
            self.pixel_sigma,
        )
        expect(
            self.frame_sigma >= 0,
            "noise.frame_sigma",
            "a standard deviation >= 0 grey levels",
            self.frame_sigma,
        )


@dataclass(frozen=True)
class World:
    """What every backend simulates: a camera, a target on its plate, image noise."""

    camera: CameraModel
    target: TargetModel
    noise: NoiseModel = field(default_factory=NoiseModel)
