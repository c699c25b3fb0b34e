<!-- The twin's scene: the Panda with its STS finger in front of the cabinet. -->
<mujoco model="sts_twin">
  <include file="panda_sts.xml"/>
  <include file="cabinet.xml"/>

  <compiler angle="radian" autolimits="true"/>
  <!-- 1 ms physics under a 500 Hz controller (sim/twin.py holds its torques for two
       steps); elliptic friction cones and noslip iterations keep a stuck finger from
       creeping along the handle -->
  <option timestep="0.001" integrator="implicitfast" cone="elliptic" noslip_iterations="4"
      impratio="1">
    <flag warmstart="enable"/>
  </option>

  <!-- cameras render at 212 x 120 without shadows, reflections or multisampling -->
  <visual>
    <global offwidth="640" offheight="480"/>
    <quality shadowsize="0" offsamples="0"/>
    <map znear="0.002" zfar="20"/>
    <headlight ambient="0.45 0.45 0.45" diffuse="0.5 0.5 0.5" specular="0.1 0.1 0.1"/>
  </visual>

  <asset>
    <texture name="floor" type="2d" builtin="checker" width="256" height="256" rgb1="0.35 0.37 0.4" rgb2="0.3 0.32 0.35"/>
    <material name="floor" texture="floor" texrepeat="8 8"/>
  </asset>

  <worldbody>
    <light name="ceiling" pos="0.4 0 2.2" dir="0 0 -1" castshadow="false" diffuse="0.6 0.6 0.6"/>
    <!-- the third size is the render grid's spacing: MuJoCo draws the plane as quads of
         that size; 0.5 m (144 quads, not 14,400) makes each software-GL render of the
         wrist and STS cameras 0.4-0.7 ms faster and changes their pixels by at most
         4 grey levels (the ceiling light's shading on the floor) -->
    <geom name="floor" type="plane" size="3 3 0.5" material="floor" contype="1" conaffinity="2"/>
    <geom name="table" type="box" size="0.3 0.5 0.02" pos="0.75 -0.3 0.31" rgba="0.45 0.45 0.45 1" contype="1" conaffinity="2"/>
    <camera name="overview" pos="-0.5 -1.1 1.2" xyaxes="0.9 -0.44 0 0.22 0.45 0.87" fovy="55"/>
  </worldbody>

  <keyframe>
    <!-- arm joints, gel pad (x, y, z, twist), door hinges -->
    <key name="home" qpos="0 -0.3 0 -2.2 0 1.9 0.785  0 0 0 0  0 0"/>
  </keyframe>
</mujoco>
