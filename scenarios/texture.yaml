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
  # legendre-redundant: on a grey texture legendre's L* is weakly conditioned and its fixed
  # point lies 1.1 mm from the goal (near_goal); the redundant set settles 0.018 mm away
  # (docs/statuses.md)
  set: legendre-redundant
control:
  gain: 0.5
  max_iterations: 1500
