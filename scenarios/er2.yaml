# ER2 of Tamtsia et al. (2012): a generic motion around and along the three axes,
# quadrilateral target of four dots, UR5 eye-in-hand in MuJoCo. Reference of every key:
# docs/scenarios.md.
description: ER2 - generic start (translation and rotation about the three axes)
backend: mujoco
target:
  shape: quadrilateral
  kind: points
  dot_radius: 0.02
desired:
  depth: 0.5
start:
  translation: [0.1, -0.1, -0.3]   # [m], along the desired camera's axes
  rpy_deg: [15.0, -10.0, 30.0]     # orbit about the target centroid
features:
  set: legendre
control:
  gain: 0.5
  interaction: mean
  max_iterations: 1500
  feature_tol: 1.0e-6
