"""A free camera in the MuJoCo scene (no arm): renders a target from any pose.

For measuring what the rendered frames give (accuracy, continuity, cost) without the arm:
``models/scene.xml`` (lights, floor, pedestal) with one target (:func:`legvs.target_scene`;
built by a hook such as :func:`legvs.textured_target`, or the default plate on which the
target's kind draws itself) and a world camera moved by setting its pose in the compiled
model.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import pinocchio as pin

from legvs import R_MUJOCO_VISION, Intrinsics, TargetModel, target_scene


class FreeCamera:
    """A world camera looking at one target.

    Args:
        target: The target model (its pose ``T_wo``, plate size).
        width, height: Resolution [pixel].
        fovy_deg: Vertical field of view [deg].
        supersamples: Factors ``k`` for which a ``kW x kH`` renderer is made.
        add_target: Target builder ``(spec, target)`` (default: :func:`legvs.target_scene`'s).
    """

    def __init__(
        self,
        target: TargetModel,
        width: int = 640,
        height: int = 480,
        fovy_deg: float = 75.0,
        supersamples: tuple[int, ...] = (1,),
        add_target: Callable[[Any, TargetModel], None] | None = None,
    ) -> None:
        spec = target_scene(target, add_target)
        import mujoco  # loaded by target_scene, with legvs's GL platform

        k = max(supersamples)
        spec.visual.global_.offwidth = max(spec.visual.global_.offwidth, k * width)
        spec.visual.global_.offheight = max(spec.visual.global_.offheight, k * height)
        spec.worldbody.add_camera(name="free_camera", fovy=fovy_deg)
        self.target = target
        self.intrinsics = Intrinsics.from_fovy(width, height, fovy_deg)
        self.model = spec.compile()
        self.data = mujoco.MjData(self.model)
        self.camera_id = self.model.camera("free_camera").id
        self.renderers = {
            s: mujoco.Renderer(self.model, s * height, s * width) for s in supersamples
        }

    def place(self, T_oc: pin.SE3) -> None:
        """Put the camera (vision frame) at ``T_oc`` in the target's frame."""
        import mujoco

        T_wc = self.target.T_wo * T_oc
        q = pin.Quaternion(T_wc.rotation @ R_MUJOCO_VISION)
        self.model.cam_pos[self.camera_id] = T_wc.translation
        self.model.cam_quat[self.camera_id] = [q.w, q.x, q.y, q.z]
        mujoco.mj_forward(self.model, self.data)

    def render(self, supersample: int = 1) -> np.ndarray:
        """``(kH, kW, 3)`` uint8 RGB frame."""
        r = self.renderers[supersample]
        r.update_scene(self.data, camera=self.camera_id)
        return r.render()

    def close(self) -> None:
        """Free the OpenGL contexts."""
        for r in self.renderers.values():
            r.close()
