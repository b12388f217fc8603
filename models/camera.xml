<!-- The eye-in-hand camera: a small housing and a MuJoCo camera at the body origin.
     MuJoCo cameras look along -z with +y up; legvs.sim.scene orients this body so that the
     camera's vision frame (x right, y down, z forward) is the tool frame composed with the
     hand-eye transform. The housing lies behind the optical centre (+z here), out of view. -->
<mujoco model="legvs_camera">
  <asset>
    <material name="housing" rgba="0.2 0.2 0.22 1"/>
  </asset>
  <worldbody>
    <body name="camera_mount">
      <geom name="housing" type="box" pos="0 0 0.02" size="0.025 0.02 0.018" material="housing"
            contype="0" conaffinity="0" mass="0.15"/>
      <camera name="eye" mode="fixed" fovy="75"/>
    </body>
  </worldbody>
</mujoco>
