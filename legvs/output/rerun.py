"""Runs as Rerun recordings (``.rrd``): frames with the detections and the goal, ``s - s*``,
the camera twist, the camera's and the arm's poses in 3-D.

One timeline ``iteration`` (a run's iteration, a servo's step) and one ``time`` [s]. Entities:

* ``camera/image``: the frame as measured; ``camera/image/detected`` (red) and
  ``camera/image/goal`` (green): the image points [pixel] of the target and of the goal;
* ``error/<name>``: each feature's ``s - s*``; ``error/norm``: ``|s - s*|``;
* ``twist/vx`` ... ``twist/wz``: the camera twist in its optical frame [m/s, rad/s];
* ``world/camera``: the camera's pose ``T_wc`` (when known) with its pinhole, the image
  shown in 3-D;
* ``world/arm/<link>``: each link's collision meshes (example-robot-data's STL files) at the
  arm's configuration of each iteration (the arm's Pinocchio model, from its URDF).

The version of ``rerun-sdk`` is pinned (``legvs[rerun]``): its API and file format change
between releases. Read a recording back with ``rerun.chunk.RrdReader`` or open it in the
Rerun viewer (``rerun FILE.rrd``).
"""

from __future__ import annotations

import contextlib
import os
from pathlib import Path
from typing import Any

import numpy as np

from legvs.errors import InputError
from legvs.records.files import create_temporary

#: The rerun-sdk release legvs writes with (``pyproject.toml``'s ``rerun`` extra).
RERUN_VERSION = "0.47.0"
TWIST_NAMES = ("vx", "vy", "vz", "wx", "wy", "wz")


def _rerun() -> Any:
    try:
        import rerun as rr
    except ImportError:
        raise InputError(
            "--rerun: expected the rerun-sdk package, got it not installed (pip install "
            "'legvs[rerun]')"
        ) from None
    return rr


class RerunLog:
    """A Rerun recording written as it goes (see the module docstring), into a temporary
    file beside ``path`` that :meth:`close` renames onto ``path``.

    Args:
        path: The ``.rrd`` file (replaced).
        name: The recording's application id (shown by the viewer).

    Raises:
        InputError: rerun-sdk not installed, or a path that cannot be written.
    """

    def __init__(self, path: str | Path, name: str = "legvs") -> None:
        rr = _rerun()
        self.rr = rr
        self.path = Path(path)
        self.rec = rr.RecordingStream(name)
        try:
            # rerun writes by name: into a file this call created (exclusively, not through
            # a link), renamed onto ``path`` at close (a link there is replaced, not followed)
            self._tmp, fd = create_temporary(self.path)
            os.close(fd)
            self.rec.save(str(self._tmp))
        except Exception as exc:  # rerun's own error for an unwritable file
            raise InputError(f"--rerun: {path}: expected a writable file, got {exc}") from None
        self._camera: tuple[float, ...] | None = None
        self._meshes: list[tuple[str, str, Any]] | None = None

    def close(self) -> None:
        """Flush and finish the file."""
        if self.rec is not None:
            self.rec.flush()
            self.rec.disconnect()
            self.rec = None
            try:
                os.replace(self._tmp, self.path)
            except OSError as exc:
                with contextlib.suppress(OSError):
                    self._tmp.unlink()
                raise InputError(
                    f"--rerun: {self.path}: expected a writable file, got {exc}"
                ) from None

    def __enter__(self) -> RerunLog:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _at(self, k: int, t: float) -> None:
        self.rec.set_time("iteration", sequence=int(k))
        self.rec.set_time("time", duration=float(t))

    def frame(
        self,
        k: int,
        t: float,
        image: np.ndarray | None,
        intrinsics: Any,
        uv: np.ndarray | None,
        uv_goal: np.ndarray | None,
    ) -> None:
        """The camera's frame of step ``k`` with the detected points and the goal [pixel]."""
        rr = self.rr
        self._at(k, t)
        i = intrinsics
        key = (i.px, i.py, i.u0, i.v0, i.width, i.height)
        if key != self._camera:  # the pinhole, in the vision convention (x right, y down)
            self._camera = key
            self.rec.log(
                "world/camera",
                rr.Pinhole(
                    focal_length=[i.px, i.py],
                    principal_point=[i.u0 + 0.5, i.v0 + 0.5],  # rerun: pixel corners at 0
                    width=i.width,
                    height=i.height,
                    camera_xyz=rr.ViewCoordinates.RDF,
                ),
                static=True,
            )
        if image is not None:
            self.rec.log("world/camera/image", rr.Image(np.ascontiguousarray(image)))
        for name, pts, colour in (("detected", uv, (230, 40, 40)), ("goal", uv_goal, (0, 160, 0))):
            if pts is not None and len(pts):
                shifted = np.asarray(pts, dtype=float) + 0.5
                self.rec.log(
                    f"world/camera/image/{name}",
                    rr.Points2D(shifted, colors=[colour], radii=3.0),
                )

    def state(
        self,
        k: int,
        t: float,
        names: tuple[str, ...] | list[str],
        error: np.ndarray | None,
        v_c: np.ndarray,
        T_wc: np.ndarray | None = None,
    ) -> None:
        """``s - s*``, the twist and the camera pose (``(4, 4)``, NaN or None: unknown)."""
        rr = self.rr
        self._at(k, t)
        if error is not None:
            e = np.asarray(error, dtype=float)
            for name, value in zip(names, e, strict=True):
                self.rec.log(f"error/{name}", rr.Scalars([float(value)]))
            self.rec.log("error/norm", rr.Scalars([float(np.linalg.norm(e))]))
        for name, value in zip(TWIST_NAMES, np.asarray(v_c, dtype=float), strict=True):
            self.rec.log(f"twist/{name}", rr.Scalars([float(value)]))
        if T_wc is not None and np.all(np.isfinite(T_wc)):
            T = np.asarray(T_wc, dtype=float)
            self.rec.log("world/camera", rr.Transform3D(translation=T[:3, 3], mat3x3=T[:3, :3]))

    def arm(self, k: int, t: float, arm: Any, q: np.ndarray) -> None:
        """The arm's links at configuration ``q`` (a :class:`legvs.robot.arm.Arm`)."""
        import pinocchio as pin

        rr = self.rr
        if self._meshes is None:
            self._meshes = _link_meshes(arm)
            for entity, mesh, _ in self._meshes:
                self.rec.log(entity, rr.Asset3D(path=mesh), static=True)
        self._at(k, t)
        pin.framesForwardKinematics(arm.model, arm.data, np.asarray(q, dtype=float))
        for entity, _, (frame, placement) in self._meshes:
            T = (arm.T_w_base * arm.data.oMf[frame] * placement).homogeneous
            self.rec.log(entity, rr.Transform3D(translation=T[:3, 3], mat3x3=T[:3, :3]))

    def trajectory(self, traj: Any, arm: Any = None) -> None:
        """A finished run's record: ``s - s*``, twists, camera poses (and the arm's links)."""
        q = traj.extra.get("q") if arm is not None else None
        for k in range(len(traj.t)):
            t = float(traj.t[k])
            self.state(k, t, traj.names, traj.error[k], traj.v_c[k], traj.T_wc[k])
            if q is not None and k < len(q):
                self.arm(k, t, arm, q[k])


def _link_meshes(arm: Any) -> list[tuple[str, str, tuple[int, Any]]]:
    """``(entity, STL path, (frame id in arm.model, placement in that frame))`` of each
    collision mesh of the arm's URDF."""
    import pinocchio as pin

    from legvs.robot.assets import share_dir

    urdf = str(arm.description.urdf_path)
    full = pin.buildModelFromUrdf(urdf)
    kind = pin.GeometryType.COLLISION
    geom = pin.buildGeomFromUrdf(full, urdf, kind, package_dirs=[str(share_dir())])
    out = []
    for g in geom.geometryObjects:
        mesh = getattr(g, "meshPath", "")
        if not mesh or not Path(mesh).is_file():
            continue
        frame = full.frames[g.parentFrame]
        if not arm.model.existFrame(frame.name):
            continue
        placement = (
            frame.placement.inverse()
            * g.placement
            * pin.SE3(np.diag(np.asarray(g.meshScale, dtype=float)), np.zeros(3))
        )
        fid = arm.model.getFrameId(frame.name)
        entity = f"world/arm/{frame.name}/{g.name}"
        out.append((entity, mesh, (fid, placement)))
    return out


class RerunFrameSink:
    """A :class:`legvs.runs.execute.FrameSink`: each iteration's frame, detections, goal
    and arm (a rendering backend's), into a :class:`RerunLog`."""

    def __init__(self, log: RerunLog, backend: Any, dt: float) -> None:
        self.log, self.backend, self.dt = log, backend, dt

    def add(self, k: int, obs: Any) -> None:
        b, t = self.backend, k * self.dt
        intr = b.intrinsics
        goal = None if b.goal_xy is None else intr.to_pixels(b.goal_xy)
        self.log.frame(k, t, getattr(b, "last_frame", None), intr, intr.to_pixels(obs.xy), goal)
        arm = getattr(b, "arm", None)
        if arm is not None and getattr(b, "q", None) is not None:
            self.log.arm(k, t, arm, b.q)

    def close(self) -> None:
        """Nothing: the log is closed by its owner."""


class RerunServoSink:
    """A :class:`legvs.real.servo.StepSink`: each :meth:`legvs.real.servo.Servo.step` (its
    frame, detections, goal, ``s - s*``, twist and the ``T_wc`` given) into a
    :class:`RerunLog` (``servo.attach(RerunServoSink(RerunLog("run.rrd")))``)."""

    def __init__(self, log: RerunLog) -> None:
        self.log = log
        self.k = 0
        self.t0: int | None = None

    def on_step(
        self,
        servo: Any,
        v_c: np.ndarray,
        stamp_ns: int,
        measured: bool,
        frame: Any,
        T_wc: np.ndarray | None = None,
    ) -> None:
        self.t0 = stamp_ns if self.t0 is None else self.t0
        k, t = self.k, (stamp_ns - self.t0) * 1e-9
        cal = servo.calibration
        uv = servo.measurement.uv if measured and servo.measurement is not None else None
        goal = cal.distort_points(servo.goal.xy_star) if len(servo.goal.xy_star) else None
        self.log.frame(k, t, np.asarray(frame), cal.intrinsics(), uv, goal)
        error = servo.error if measured else None
        self.log.state(k, t, servo.goal.features.names(), error, v_c, T_wc)
        self.k += 1

    def close(self) -> None:
        self.log.close()
