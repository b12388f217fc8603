# A ROS camera_info calibration of the camera legvs simulates by default:
# 640x480, vertical field of view 75 deg, so fx = fy = 240 / tan(37.5 deg) = 312.774 px,
# principal point at the image centre (pixel centres at integers), no distortion.
# Use it with `legvs detect` and `legvs.Servo` on frames rendered by legvs
# (examples/real_camera.py), or replace it by your camera's own file.
image_width: 640
image_height: 480
camera_name: legvs_sim_camera
camera_matrix:
  rows: 3
  cols: 3
  data:
  - 312.77408948188935
  - 0.0
  - 319.5
  - 0.0
  - 312.77408948188935
  - 239.5
  - 0.0
  - 0.0
  - 1.0
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data:
  - 0.0
  - 0.0
  - 0.0
  - 0.0
  - 0.0
rectification_matrix:
  rows: 3
  cols: 3
  data:
  - 1.0
  - 0
  - 0
  - 0
  - 1.0
  - 0
  - 0
  - 0
  - 1.0
projection_matrix:
  rows: 3
  cols: 4
  data:
  - 312.77408948188935
  - 0.0
  - 319.5
  - 0.0
  - 0.0
  - 312.77408948188935
  - 239.5
  - 0.0
  - 0.0
  - 0.0
  - 1.0
  - 0.0
