# ER2 with another arm of example-robot-data: the 7-DOF Franka Panda. Only the joints of
# the tool frame's chain move (the fingers are locked); IK seeds and velocity gains follow
# the generic rules (docs/scenarios.md). The camera is 2 cm beyond the fingertips' centre.
description: ER2 on a Franka Panda (any example-robot-data arm works the same way)
backend: mujoco
robot:
  urdf: panda_description/urdf/panda.urdf
  tool_frame: panda_hand_tcp
target: {shape: quadrilateral, kind: points}
start:
  translation: [0.1, -0.1, -0.3]
  rpy_deg: [15.0, -10.0, 30.0]
features: {set: legendre}
control: {gain: 0.5, max_iterations: 1500}
