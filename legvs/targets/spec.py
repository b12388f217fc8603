"""A scenario's ``target`` section: the keys every kind shares, each declared once.

Each kind declares its own frozen spec next to its :class:`~legvs.targets.base.Target`
(``PointsSpec`` in :mod:`legvs.targets.points`, ...): a subclass of :class:`TargetSpec` that
lists its keys (the fields declared here, and its own), their defaults and bounds, and its
rules across keys (:meth:`TargetSpec.check`). The schema reads the section as the kind its
``kind`` key names (a tagged union, :func:`legvs.core.fields.tagged`); the kinds are listed
once, in :data:`legvs.targets.TARGET_KINDS`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

from legvs.core.fields import opt
from legvs.errors import expect

#: Symmetric target of the paper's simulations: a square of side 0.2 m.
SQUARE = np.array([[-0.1, 0.1], [0.1, 0.1], [0.1, -0.1], [-0.1, -0.1]])
SQUARE.flags.writeable = False

#: Non-symmetric quadrilateral (the text's second point is garbled; this reading is used).
QUADRILATERAL = np.array([[-0.1, 0.1], [0.1, 0.0], [0.35, -0.45], [-0.01, -0.25]])
QUADRILATERAL.flags.writeable = False

#: The paper's point sets by name (scenario ``target.shape``).
TARGETS: dict[str, np.ndarray] = {"square": SQUARE, "quadrilateral": QUADRILATERAL}

#: Point-set shapes (dots or polygon vertices): the paper's, or ``custom`` points.
POINT_SHAPES: tuple[str, ...] = (*TARGETS, "custom")

#: Largest length of a target, and of its coordinates on its plane [m] (as ``desired.depth``):
#: a target of any size in view of the goal and its moments stay far within a float.
MAX_LENGTH = 100.0

#: Default target pose: on a plate 2 cm above the floor, 0.45 m in front of the arm, its
#: frame turned so that the desired camera (parallel, looking down) has the UR5's
#: tool-down orientation: ``x_o = -y_w``, ``y_o = -x_w``, ``z_o = -z_w`` (into the plate).
T_WO_DEFAULT = pin.SE3(
    np.array([[0.0, -1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, -1.0]]), np.array([0.45, 0.0, 0.02])
)


def length(v: float) -> bool:
    """A length in ``(0, MAX_LENGTH]`` [m]."""
    return 0 < v <= MAX_LENGTH


def coordinates(v: tuple) -> bool:
    """Every coordinate of the ``[[x, y], ...]`` ``v`` within :data:`MAX_LENGTH` (False for
    a value of another shape)."""
    try:
        return all(abs(x) <= MAX_LENGTH for p in v for x in p)
    except TypeError:
        return False


@dataclass(frozen=True)
class PoseSpec:
    """A pose: translation [m], then roll-pitch-yaw ``Rz(yaw) Ry(pitch) Rx(roll)`` [deg]."""

    translation: tuple[float, float, float] = opt((0.0, 0.0, 0.0), "translation [m]")
    rpy_deg: tuple[float, float, float] = opt((0.0, 0.0, 0.0), "roll, pitch, yaw [deg]")

    @classmethod
    def of(cls, T: pin.SE3) -> PoseSpec:
        """The spec of a pose (rpy rounded to 1e-9 deg)."""
        rpy = np.round(np.degrees(pin.rpy.matrixToRpy(T.rotation)), 9) + 0.0
        return cls(tuple(float(x) for x in T.translation), tuple(float(x) for x in rpy))

    def se3(self) -> pin.SE3:
        R = pin.rpy.rpyToMatrix(*np.radians(self.rpy_deg))
        return pin.SE3(R, np.array(self.translation, dtype=float))


# -- the keys several kinds share, declared once -------------------------------------------
def kind_key(kind: str) -> Any:
    """The ``kind`` key of the kind ``kind`` (the tag that chooses its spec)."""
    return opt(
        kind,
        "dots (discrete moments), a printed region, a grey-level texture (photometric), or a "
        "scene: an image printed as a poster that may overflow the view (weighted "
        "photometric moments)",
    )


def shape_key(default: str, choices: tuple[str, ...]) -> Any:
    """The ``shape`` key, with the shapes a kind takes."""
    return opt(
        default,
        "the paper's point sets, custom points or components, a curve, or an image file",
        choices=choices,
    )


def points_key(what: str) -> Any:
    """The ``points`` key: ``what`` the custom points are (dot centres, polygon vertices)."""
    return opt(
        None,
        f"[[x, y], ...] [m] when shape is custom ({what})",
        check=coordinates,
        expected="coordinates within +-100 m",
    )


def image_key() -> Any:
    """The ``image`` key."""
    return opt(None, "PNG or JPEG file, relative to the scenario file (shape image)")


def width_key() -> Any:
    """The ``width`` key: the printed image's width."""
    return opt(
        0.3,
        "printed width of the image [m] (shape image)",
        check=length,
        expected="a width in (0, 100] m",
    )


def texel_key() -> Any:
    """The ``texel`` key: the printed texture's texel."""
    return opt(
        2.5e-4,
        "texel of the printed texture [m] (mujoco; dots, polygons and curves are printed by "
        "exact coverage, images repeat their texels into blocks of at most this)",
        check=lambda v: 1e-5 <= v <= 0.05,
        expected="a texel in [1e-5, 0.05] m",
    )


def plate_margin_key() -> Any:
    """The ``plate_margin`` key (every kind)."""
    return opt(
        None,
        "white plate around the target [m] (mujoco); null: sized to cover what the camera "
        "sees from the goal and the start (at least 0.25 m). A dense target needs plate all "
        "around it in view: a margin set smaller than its views need is refused",
        check=lambda v: 0 <= v <= 2,
        expected="a margin in [0, 2] m",
    )


def pose_key() -> Any:
    """The ``pose`` key (every kind): the target frame in the MuJoCo world."""
    return opt(PoseSpec.of(T_WO_DEFAULT), "target frame in the world (mujoco)")


@dataclass(frozen=True)
class TargetSpec:
    """Base of the kinds' specs. A kind's spec declares ``shape`` (:func:`shape_key`, the
    shapes it takes) and ``kind`` (:func:`kind_key`), then its own keys, then the keys of
    every kind: ``plate_margin`` (:func:`plate_margin_key`) and ``pose`` (:func:`pose_key`,
    a :class:`PoseSpec`)."""

    shape: str
    kind: str

    def given_points(self) -> np.ndarray | tuple | None:
        """The points the section gives [m]: its custom ``points``, a named point set's, or
        None (a curve, an image, components)."""
        if self.shape == "custom":
            return getattr(self, "points", None)
        return TARGETS.get(self.shape)

    def check(self, path: str) -> None:
        """The kind's rules across its keys (called once its keys are read).

        Args:
            path: The section's key path (``target``), which errors name.

        Raises:
            InputError: naming the key, e.g. ``target.points: expected ...``.
        """
        if self.shape == "image":
            expect(
                getattr(self, "image", None) is not None,
                f"{path}.image",
                f"an image file when {path}.shape is image",
                None,
            )

    def check_custom_points(self, path: str, min_points: int, others: bool = False) -> None:
        """``points`` given exactly when ``shape`` is custom (unless ``others``: another key
        gives the shape), with at least ``min_points`` points."""
        points = getattr(self, "points", None)
        if self.shape != "custom":
            expect(points is None, f"{path}.points", f"null unless {path}.shape is custom", points)
            return
        if not others:
            expect(
                points is not None,
                f"{path}.points",
                f"a list of [x, y] when {path}.shape is custom",
                None,
            )
        if points is not None:
            expect(
                len(points) >= min_points,
                f"{path}.points",
                f"at least {min_points} points for kind {self.kind}",
                points,
            )
