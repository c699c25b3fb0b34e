<!--
  A wall cabinet with two doors on spring hinges, facing the robot (-x).
  Left door (+y): flat metal handle. Right door (-y): spherical glass knob.
  Each door's hinge is on its outer edge; doors open toward the robot, angle >= 0.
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
    <!-- carcass: front plane x = 0.70, doors span z 0.25..0.65, y -0.37..0.37 -->
    <body name="cabinet" pos="0.70 0 0.45" childclass="cabinet">
      <geom name="cabinet_back" type="box" size="0.01 0.39 0.22" pos="0.30 0 0" material="carcass"/>
      <geom name="cabinet_top" type="box" size="0.16 0.39 0.01" pos="0.15 0 0.21" material="carcass"/>
      <geom name="cabinet_bottom" type="box" size="0.16 0.39 0.01" pos="0.15 0 -0.21" material="carcass"/>
      <geom name="cabinet_left" type="box" size="0.16 0.01 0.22" pos="0.15 0.38 0" material="carcass"/>
      <geom name="cabinet_right" type="box" size="0.16 0.01 0.22" pos="0.15 -0.38 0" material="carcass"/>
      <geom name="cabinet_divider" type="box" size="0.15 0.004 0.20" pos="0.16 0 0" material="carcass"/>

      <!-- left door: hinge at y = +0.37; opening turns the free edge toward -x -->
      <body name="door_flat" pos="-0.009 0.37 0">
        <inertial mass="1.2" pos="0 -0.18 0" diaginertia="0.016 0.016 0.013"/>
        <joint name="hinge_flat" axis="0 0 -1"/>
        <geom name="door_flat_panel" type="box" size="0.009 0.178 0.198" pos="0 -0.18 0"/>
        <!-- flat bar handle: a metal plate standing 45 mm off the door, faces along y -->
        <geom name="flat_handle_post_top" type="box" size="0.02 0.003 0.006" pos="-0.029 -0.31 0.05" material="metal"/>
        <geom name="flat_handle_post_bottom" type="box" size="0.02 0.003 0.006" pos="-0.029 -0.31 -0.05" material="metal"/>
        <geom name="flat_handle" type="box" size="0.0225 0.003 0.065" pos="-0.0315 -0.31 0" material="metal" friction="0.8 0.004 0.0001"/>
      </body>

      <!-- right door: hinge at y = -0.37; opening turns the free edge toward -x -->
      <body name="door_knob" pos="-0.009 -0.37 0">
        <inertial mass="1.2" pos="0 0.18 0" diaginertia="0.016 0.016 0.013"/>
        <joint name="hinge_knob" axis="0 0 1"/>
        <geom name="door_knob_panel" type="box" size="0.009 0.178 0.198" pos="0 0.18 0"/>
        <geom name="glass_knob_stem" type="cylinder" size="0.007 0.015" pos="-0.024 0.31 0" euler="0 1.5708 0" material="glass"/>
        <geom name="glass_knob" type="sphere" size="0.018" pos="-0.057 0.31 0" material="glass" friction="1.0 0.004 0.0001"/>
      </body>
    </body>
  </worldbody>
</mujoco>
