# A textured scene larger than the view: images/poster.png (drawn by scripts/draw_targets.py)
# printed 1.2 m x 0.9 m, seen from 0.5 m by a free-flying 320x240 camera that renders it by
# warping the poster through the plane's homography (no MuJoCo). Weighted photometric moments:
# the border weight brings content entering or leaving the view to zero. The start is that of
# the reference library's photometric example relative to its goal: 0.2 m farther along the
# optical axis, turned 15, -5, 20 degrees. The set is Tchebichef moments of the weighted frame at
# its operating gain (tuned on a separate seed), the set that reaches the goal most often on
# scenes (reports/RESULTS.md, "Textured scenes").
description: textured scene (poster 1.2 x 0.9 m), free-flying camera, Tchebichef moments of the weighted frame
backend: kinematic
camera:
  resolution: [320, 240]
target:
  shape: image
  kind: scene
  image: images/poster.png
  width: 1.2
start:
  translation: [0.0, 0.0, -0.2]
  rpy_deg: [15.0, -5.0, 20.0]
features:
  set: tchebichef
control:
  gain: 8.0
  max_iterations: 1500
