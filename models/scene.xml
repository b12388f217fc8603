<!-- legvs eye-in-hand scene: floor, lights, a pedestal for the arm, a mount point for the
     target. The arm (compiled from example-robot-data's URDF at run time), the camera mount
     (camera.xml) and the target (built from its parameters) are attached by legvs.sim.scene. -->
<mujoco model="legvs_scene">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002" integrator="implicitfast"/>
  <statistic center="0.3 0 0.5" extent="1.2"/>

  <visual>
    <!-- Fast off-screen rendering: no shadows, no multisampling (see DESIGN.md). -->
    <quality shadowsize="0" offsamples="0"/>
    <headlight ambient="0.5 0.5 0.5" diffuse="0.4 0.4 0.4" specular="0 0 0"/>
    <global offwidth="1280" offheight="960"/>
    <map znear="0.01"/>
  </visual>

  <asset>
    <!-- Everything but the target's ink is light, so a fixed dark threshold segments it. -->
    <material name="floor" rgba="0.82 0.84 0.86 1" emission="0.5" specular="0"/>
    <material name="pedestal" rgba="0.75 0.76 0.78 1" emission="0.4" specular="0"/>
    <material name="robot" rgba="0.72 0.75 0.8 1" emission="0.3" specular="0.1"/>
    <material name="plate" rgba="1 1 1 1" emission="1" specular="0"/>
    <material name="ink" rgba="0 0 0 1" emission="0" specular="0" reflectance="0"/>
    <material name="housing" rgba="0.2 0.2 0.22 1"/>
  </asset>

  <worldbody>
    <light name="key" pos="0.6 -0.6 2.5" dir="-0.2 0.2 -1" diffuse="0.4 0.4 0.4" castshadow="false"/>
    <geom name="floor" type="box" pos="0 0 -0.01" size="3 3 0.01" material="floor" contype="0" conaffinity="0"/>
    <geom name="pedestal" type="cylinder" pos="0 0 0.3" size="0.09 0.3" material="pedestal"
          contype="0" conaffinity="0"/>
    <!-- The arm's base link is attached here (top of the pedestal). -->
    <site name="robot_mount" pos="0 0 0.6"/>
    <!-- Scene camera for videos of the arm. -->
    <camera name="overview" pos="1.6 -1.4 1.4" xyaxes="0.66 0.75 0 -0.35 0.31 0.88" fovy="45"/>
  </worldbody>
</mujoco>
