# A smooth non-convex closed curve (a three-lobed "bean": r(t) = R (1 + 0.22 cos 3t +
# 0.12 cos(2t - 0.5))), UR5 eye-in-hand in MuJoCo; exact moments by the periodic trapezoid rule.
description: region target - smooth non-convex curve
backend: mujoco
target:
  plate_margin: 0.6
  shape: star
  kind: region
  radius: 0.1
  harmonics: [[3, 0.22, 0.0], [2, 0.12, 0.5]]
start:
  translation: [0.05, -0.05, -0.2]
  rpy_deg: [10.0, -8.0, 25.0]
features:
  set: legendre
control:
  gain: 0.5
  max_iterations: 1500
