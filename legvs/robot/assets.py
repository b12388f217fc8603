"""Robot descriptions from the installed ``example-robot-data`` package.

``example-robot-data`` ships URDF and meshes only (no Python loader); its files live under
``<site-packages>/cmeel.prefix/share/example-robot-data/robots/``. They are found through the
installed distribution, never through a copied tree. The same URDF feeds Pinocchio (the
kinematics) and MuJoCo (the simulation); :func:`urdf_for_mujoco` adapts it for MuJoCo's
compiler: visual (DAE) elements dropped, ``package://`` paths resolved, fixed links kept.
"""

from __future__ import annotations

import importlib.metadata
import re
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

from legvs.errors import InputError, expect


@lru_cache(maxsize=1)
def share_dir() -> Path:
    """``.../cmeel.prefix/share`` of the installed ``example-robot-data`` distribution."""
    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError as exc:
        raise InputError(
            "robot: expected the package 'example-robot-data' to be installed, got none "
            "(pip install example-robot-data)"
        ) from exc
    path = Path(str(dist.locate_file("cmeel.prefix/share")))
    if not (path / "example-robot-data" / "robots").is_dir():
        raise InputError(f"robot: expected example-robot-data's robots under {path}, got none")
    return path


def robots_dir() -> Path:
    """Folder holding every ``<name>_description`` of example-robot-data."""
    return share_dir() / "example-robot-data" / "robots"


@dataclass(frozen=True)
class RobotDescription:
    """An arm of example-robot-data and what legvs needs to know about it.

    Attributes:
        name: Short name used in scenarios (``ur5``).
        urdf: URDF path relative to :func:`robots_dir`.
        tool_frame: Name of the flange frame the camera is mounted on. Only the joints of
            its kinematic chain are moved; others (e.g. gripper fingers) are locked.
        q_home: Configuration of those joints seeding the IK, e.g. with the tool pointing
            down [rad]; None: the middle of the joint limits.
        kv: Velocity-servo gain of each of those joints [N m s/rad]; None: twice the
            joint's effort limit per rad/s.
    """

    name: str
    urdf: str
    tool_frame: str
    q_home: tuple[float, ...] | None = None
    kv: tuple[float, ...] | None = None

    @property
    def urdf_path(self) -> Path:
        path = robots_dir() / self.urdf
        if not path.is_file():
            raise InputError(f"robot.urdf: expected a file under {robots_dir()}, got {self.urdf}")
        return path


#: Arms known by name (``robot.name``): every arm of example-robot-data with six or more
#: joints to its tool frame that reaches the scene's workspace from its mount (the camera
#: 0.5 m above the target, 0.6 m in front of the base) inside its joint limits. The tool
#: frame's z axis is its approach axis, so the default hand-eye transform
#: (:data:`legvs.sim.models.HAND_EYE_DEFAULT`: camera 5 cm off that axis, 2 cm ahead,
#: looking along it) mounts the camera on each. ``q_home`` is the arm's configuration at
#: ER2's desired pose (the first IK seed); ``kv`` the generic rule unless given. Any other
#: example-robot-data arm: ``robot.urdf`` and ``robot.tool_frame`` in the scenario.
ROBOTS: dict[str, RobotDescription] = {
    "ur5": RobotDescription(
        name="ur5",
        urdf="ur_description/urdf/ur5_robot.urdf",
        tool_frame="tool0",
        q_home=(0.0, -1.9, 1.9, -1.571, -1.571, 0.0),
        kv=(400.0, 400.0, 300.0, 60.0, 60.0, 40.0),
    ),
    "ur10": RobotDescription(
        name="ur10",
        urdf="ur_description/urdf/ur10_robot.urdf",
        tool_frame="tool0",
        q_home=(-0.38, -0.86, 2.22, -2.93, -1.57, -0.38),
    ),
    "panda": RobotDescription(
        name="panda",
        urdf="panda_description/urdf/panda.urdf",
        tool_frame="panda_hand_tcp",
        q_home=(0.02, 0.98, -0.16, -1.66, 0.26, 2.61, 2.07),
    ),
    "xarm7": RobotDescription(
        name="xarm7",
        urdf="xarm_description/urdf/xarm7.urdf",
        tool_frame="link_eef",
        q_home=(-0.07, 1.47, -0.11, 2.18, 0.17, 0.72, 1.37),
        # the generic rule's gains (2 x effort) leave ER2 1.9 mm off after 1,500 iterations;
        # 5x (10 x effort) converge
        kv=(500.0, 500.0, 300.0, 300.0, 300.0, 200.0, 200.0),
    ),
}


def robot_description(name: str) -> RobotDescription:
    """Look up a :data:`ROBOTS` entry."""
    expect(name in ROBOTS, "robot.name", f"one of {sorted(ROBOTS)}", name)
    return ROBOTS[name]


def urdf_for_mujoco(path: Path) -> str:
    """The URDF text, ready for ``mujoco.MjSpec.from_string``.

    MuJoCo cannot read the DAE visual meshes, so ``<visual>`` elements are removed and the
    STL collision meshes are displayed instead; ``package://`` URIs become absolute paths;
    ``fusestatic="false"`` keeps fixed links such as ``tool0`` as bodies.
    """
    text = path.read_text()
    text = re.sub(r"<visual\b.*?</visual>", "", text, flags=re.S)
    text = text.replace("package://", f"{share_dir()}/")
    extension = (
        '<mujoco><compiler fusestatic="false" discardvisual="false" '
        'balanceinertia="true" strippath="false"/></mujoco>'
    )
    text, n = re.subn(r"(<robot\b[^>]*>)", r"\1" + extension, text, count=1)
    if n != 1:
        raise InputError(f"{path}: expected a <robot> element, got none")
    return text
