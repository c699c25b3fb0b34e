<!--
  A wall cabinet with two doors on spring hinges, facing the robot (-x).
  Bottom door: flat metal handle. Top door: spherical glass knob. Both are hinged
  on their right edge (seen from the robot) and open toward the robot, angle >= 0.
  Hinge damping and dry friction are set here; the self-closing spring, which acts
  only in a region near closed (like a cabinet's self-closing hinge cam), is applied
  by sim/cabinet.py because MuJoCo's joint springs act everywhere.
  Environment geoms use contact bit 1 and touch only the robot (bit 2).
-->
<mujoco model="cabinet">
  <default>
    <default class="cabinet">
      <geom contype="1" conaffinity="2" material="wood" friction="0.6 0.005 0.0001"/>
      <joint type="hinge" axis="0 0 1" damping="0.4" frictionloss="0.15" armature="0.01" range="0 1.75"/>
    </default>
  </default>

  <asset>
    <texture name="wood" type="2d" builtin="flat" width="64" height="64" rgb1="0.62 0.48 0.33" rgb2="0.5 0.38 0.25" mark="random" random="0.3" markrgb="0.55 0.42 0.3"/>
    <material name="wood" texture="wood" rgba="1 1 1 1"/>
    <material name="carcass" rgba="0.85 0.83 0.78 1"/>
    <material name="metal" rgba="0.72 0.74 0.78 1" specular="0.8" shininess="0.8"/>
    <material name="glass" rgba="0.75 0.9 0.95 0.55" specular="0.9" shininess="0.9"/>
  </asset>

  <worldbody>
    <!-- carcass: front plane x = 0.78, centred at y = -0.35 and z = 0.56; two doors stacked, both hinged on the right
         (y = -0.55) and opening toward the robot; bottom door z 0.35..0.55 with the
         flat handle, top door z 0.57..0.77 with the glass knob (heights at which
         opening either door keeps the Panda's wrist clear of joint 5's limit) -->
    <body name="cabinet" pos="0.78 -0.30 0.56" childclass="cabinet">
      <geom name="cabinet_back" type="box" size="0.01 0.27 0.23" pos="0.30 -0.05 0" material="carcass"/>
      <geom name="cabinet_top" type="box" size="0.16 0.27 0.01" pos="0.15 -0.05 0.22" material="carcass"/>
      <geom name="cabinet_bottom" type="box" size="0.16 0.27 0.01" pos="0.15 -0.05 -0.22" material="carcass"/>
      <geom name="cabinet_shelf" type="box" size="0.15 0.26 0.006" pos="0.16 -0.05 0" material="carcass"/>
      <geom name="cabinet_left" type="box" size="0.16 0.01 0.23" pos="0.15 0.21 0" material="carcass"/>
      <geom name="cabinet_right" type="box" size="0.16 0.01 0.23" pos="0.15 -0.31 0" material="carcass"/>

      <!-- bottom door: hinge at y = -0.25, free edge at y = +0.15 -->
      <body name="door_flat" pos="-0.009 -0.25 -0.11">
        <inertial mass="0.9" pos="0 0.2 0" diaginertia="0.004 0.012 0.012"/>
        <joint name="hinge_flat"/>
        <geom name="door_flat_panel" type="box" size="0.009 0.198 0.098" pos="0 0.2 0"/>
        <!-- flat bar handle: a metal plate standing 45 mm off the door; its faces look along y -->
        <geom name="flat_handle_post_top" type="box" size="0.02 0.003 0.006" pos="-0.029 0.35 0.05" material="metal"/>
        <geom name="flat_handle_post_bottom" type="box" size="0.02 0.003 0.006" pos="-0.029 0.35 -0.05" material="metal"/>
        <geom name="flat_handle" type="box" size="0.0225 0.003 0.062" pos="-0.0315 0.35 0" material="metal" friction="0.8 0.004 0.0001"/>
      </body>

      <!-- top door: hinge at y = -0.25, free edge at y = +0.15 -->
      <body name="door_knob" pos="-0.009 -0.25 0.11">
        <inertial mass="0.9" pos="0 0.2 0" diaginertia="0.004 0.012 0.012"/>
        <joint name="hinge_knob"/>
        <geom name="door_knob_panel" type="box" size="0.009 0.198 0.098" pos="0 0.2 0"/>
        <geom name="glass_knob_stem" type="cylinder" size="0.007 0.015" pos="-0.024 0.35 0" euler="0 1.5708 0" material="glass"/>
        <geom name="glass_knob" type="sphere" size="0.018" pos="-0.057 0.35 0" material="glass" friction="1.0 0.004 0.0001"/>
      </body>
    </body>
  </worldbody>

  <!-- locks that hold a door shut, switched on for calibration against the knob -->
  <equality>
    <joint name="lock_flat" joint1="hinge_flat" polycoef="0 0 0 0 0" active="false"/>
    <joint name="lock_knob" joint1="hinge_knob" polycoef="0 0 0 0 0" active="false"/>
  </equality>
</mujoco>
