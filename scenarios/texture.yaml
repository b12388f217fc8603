# A grey-level image printed on the plate (images/blobs.png, drawn by scripts/draw_targets.py):
# photometric moments, the ink's darkness as weights, no threshold. UR5 eye-in-hand in MuJoCo.
description: texture target - grey-level blobs
backend: mujoco
target:
  plate_margin: 0.6
  shape: image
  kind: texture
  image: images/blobs.png
  width: 0.3
start:
  translation: [0.05, -0.05, -0.2]
  rpy_deg: [10.0, -8.0, 25.0]
features:
  set: legendre
control:
  gain: 0.5
  max_iterations: 1500
