# A user's binary image printed on the plate (images/letter.png: a bold "R" with a hole,
# drawn by scripts/draw_targets.py), thresholded: dark = target. UR5 eye-in-hand in MuJoCo.
description: image file target - binary letter
backend: mujoco
# The camera renders at 4x, chosen from the image (camera.supersample left out): its 0.39 mm
# texels are about half a pixel of a 2x render at the goal, where their staircase edges would
# alias.
target:
  plate_margin: 0.6
  shape: image
  kind: region
  image: images/letter.png
  width: 0.25
start:
  translation: [0.05, -0.05, -0.2]
  rpy_deg: [10.0, -8.0, 25.0]
features:
  set: legendre
control:
  gain: 0.5
  max_iterations: 1500
