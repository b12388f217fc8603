"""``legvs run --view``: MuJoCo's passive viewer as one more frame sink of a run.

The viewer's window is a GLFW (GLX) context; an EGL off-screen context in the same process
makes its buffer swaps fail (GLXBadDrawable, measured under Xvfb). MuJoCo's GL platform is
fixed when MuJoCo is first imported, so the command line selects ``glfw`` for both, before
anything imports MuJoCo (:func:`prepare_viewer`); no restart of the process is needed.
"""

from __future__ import annotations

import os
import sys
import threading
import time
from collections.abc import Callable

from legvs.errors import LegvsError
from legvs.sim.base import Backend
from legvs.sim.gl import use_gl


def prepare_viewer(backend: str) -> None:
    """Check that a viewer can open, and select MuJoCo's ``glfw`` platform.

    Raises:
        LegvsError: no display, or a backend that renders nothing.
    """
    if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        raise LegvsError(
            "run --view: no display available (DISPLAY is not set); run without "
            "--view to record plots and videos instead"
        )
    if backend != "mujoco":
        raise LegvsError(f"run --view: expected backend mujoco, got {backend}")
    use_gl("glfw")


class Viewer:
    """A frame sink showing the simulated arm live (seen from the scene's ``overview`` camera).

    Args:
        sim: The eye-in-hand backend (:class:`legvs.sim.mujoco.EyeInHand`).
    """

    def __init__(self, sim: Backend) -> None:
        import mujoco
        import mujoco.viewer

        model = getattr(sim, "scene").model  # noqa: B009  (the eye-in-hand backend's scene)
        before = set(threading.enumerate())
        self.handle = mujoco.viewer.launch_passive(
            model, sim.data, show_left_ui=False, show_right_ui=False
        )
        # The handle does not expose the viewer's thread; keep it to join at close.
        self.threads = [t for t in threading.enumerate() if t not in before]
        self.handle.cam.type = mujoco.mjtCamera.mjCAMERA_FIXED
        self.handle.cam.fixedcamid = model.camera("overview").id

    def add(self, k: int, obs: object) -> None:
        self.handle.sync()

    def close(self) -> None:
        if sys.stdin.isatty() and self.handle.is_running():
            if sys.stderr.isatty():
                sys.stderr.write("\n")  # below the progress bar, which is still drawn
            print("legvs run --view: run ended; close the viewer window to exit")
            try:
                while self.handle.is_running():
                    time.sleep(0.05)
            except KeyboardInterrupt:
                pass
        self.handle.close()
        # Join the viewer thread: it still destroys its window after is_running() turns
        # False, and GLFW's atexit teardown segfaults if it runs meanwhile (measured: 2
        # exits in 6 crashed when waiting on is_running() only).
        for thread in self.threads:
            thread.join(timeout=10.0)


def viewer_sink() -> Callable[[Backend], Viewer]:
    """The factory :func:`legvs.runs.execute.simulate` calls once the backend exists."""
    return Viewer
