# The paper's simulations (Figs. 2-3): free-flying camera, the symmetric square of four
# points, 0.5 px image noise. With noise |s - s*| never reaches a tiny tolerance, so the
# run stops on the pose thresholds.
description: free-flying camera, square of four points, image noise
backend: kinematic
target:
  shape: square
  kind: points
start:
  translation: [0.1, -0.1, -0.3]
  rpy_deg: [15.0, -10.0, 30.0]
features:
  set: legendre
control:
  gain: 0.5
  max_iterations: 800
  translation_tol: 0.002
  rotation_tol: 0.2
noise:
  pixel_sigma: 0.5
  seed: 1
