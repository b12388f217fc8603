# A filled, non-convex pentagon (dense moments), UR5 eye-in-hand in MuJoCo, ER2-like start.
# Printed as a texture on the plate, rendered supersampled (2x: chosen from the target, camera.supersample) and measured by grey-level moments.
description: region target - black non-symmetric polygon on a white plate
backend: mujoco
target:
  plate_margin: 0.6
  shape: custom
  kind: region
  points: [[-0.12, 0.08], [0.1, 0.05], [0.15, -0.1], [0.0, -0.02], [-0.1, -0.12]]
start:
  translation: [0.05, -0.05, -0.2]
  rpy_deg: [10.0, -8.0, 25.0]
features:
  set: legendre
control:
  gain: 0.5
  max_iterations: 1500
