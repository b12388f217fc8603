# ER1 of Tamtsia et al. (2012): pure translation along the optical axis, from 1.0 m to
# the desired 0.5 m, gain 0.5, quadrilateral target, UR5 eye-in-hand in MuJoCo.
description: ER1 - pure translation toward the target (1.0 m -> 0.5 m)
backend: mujoco
target:
  shape: quadrilateral
  kind: points
desired:
  depth: 0.5
start:
  translation: [0.0, 0.0, -0.5]
features:
  set: legendre
control:
  gain: 0.5
  max_iterations: 1500
