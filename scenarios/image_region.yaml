# A user's binary image printed on the plate (images/letter.png: a bold "R" with a hole,
# drawn by scripts/draw_targets.py), thresholded: dark = target. UR5 eye-in-hand in MuJoCo.
description: image file target - binary letter
backend: mujoco
camera:
  # 4x, not the 2x of the other dense scenarios: the letter's 0.39 mm texels are about half a
  # pixel of the 2x render at the goal, and their staircase edges alias there (feature floor
  # 2.9e-4, final error 0.55 mm / 0.065 deg); at 4x the floor is 1.4e-4 and the run from this
  # start ends 0.19 mm / 0.019 deg away, for about 3x the time per frame (reports/dense-targets.md)
  supersample: 4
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
