# A non-convex polygon with a hole (a frame-like "L" with a window), UR5 eye-in-hand in MuJoCo.
# Printed as a texture on the plate, rendered supersampled (2x: chosen from the target, camera.supersample) and measured by grey-level moments.
description: region target - non-convex polygon with a hole
backend: mujoco
target:
  plate_margin: 0.6
  shape: custom
  kind: region
  components:
    - outer: [[-0.12, 0.1], [0.06, 0.1], [0.06, -0.02], [0.14, -0.02], [0.14, -0.12], [-0.12, -0.12]]
      holes:
        - [[-0.07, 0.05], [0.01, 0.05], [0.01, -0.06], [-0.07, -0.06]]
start:
  translation: [0.05, -0.05, -0.2]
  rpy_deg: [10.0, -8.0, 25.0]
features:
  set: legendre
control:
  gain: 0.5
  max_iterations: 1500
