<!--
  Franka Emika Panda with one see-through-your-skin (STS) finger and a wrist camera.

  Our own model built from primitive geoms. Kinematics, joint limits, torque limits
  and link inertial parameters are Franka's published values (the same that the
  identified-dynamics literature and MuJoCo Menagerie use). Joint torques come from
  the Cartesian impedance controller in sim/controller.py through `motor` actuators
  whose ctrlrange is the torque limit, so MuJoCo clips them.

  The STS finger replaces the gripper fingers: a housing on the hand's axis, a
  compliant gel pad (a light body on three slide joints and a twist hinge, whose
  springs are the gel's normal, shear and torsional stiffness) and a camera inside
  the housing looking out through the membrane. Site `tool` is the membrane centre
  on the housing (so measured poses are arm kinematics, as on the real robot), +z out
  of the membrane.
-->
<mujoco model="panda_sts">
  <compiler angle="radian" autolimits="true"/>

  <default>
    <default class="panda">
      <!-- stiff joint limits: the default soft limit lets a saturated joint sink 0.05 rad past its stop -->
      <joint axis="0 0 1" armature="0.1" damping="0.1" range="-2.8973 2.8973" solreflimit="0.004 1" solimplimit="0.95 0.99 0.001"/>
      <motor ctrlrange="-87 87"/>
      <default class="visual">
        <geom contype="0" conaffinity="0" group="2" material="panda_white"/>
      </default>
      <!-- robot collision geoms touch only the environment (bit 1); never each other -->
      <default class="collision">
        <geom contype="2" conaffinity="1" group="3" rgba="0.6 0.6 0.9 0.3"/>
      </default>
    </default>
  </default>

  <asset>
    <material name="panda_white" rgba="0.93 0.93 0.93 1" specular="0.3"/>
    <material name="panda_black" rgba="0.2 0.2 0.2 1" specular="0.2"/>
    <material name="sts_shell" rgba="0.12 0.12 0.14 1"/>
    <material name="sts_gel" rgba="0.85 0.9 1.0 0.25"/>
  </asset>

  <worldbody>
    <body name="link0" childclass="panda">
      <inertial mass="0.629769" pos="-0.041018 -0.00014 0.049974"
          fullinertia="0.00315 0.00388 0.004285 8.2904e-7 0.00015 8.2299e-6"/>
      <geom class="visual" type="cylinder" size="0.075 0.07" pos="-0.03 0 0.07" material="panda_black"/>
      <body name="link1" pos="0 0 0.333">
        <inertial mass="4.970684" pos="0.003875 0.002081 -0.04762"
            fullinertia="0.70337 0.70661 0.0091170 -0.00013900 0.0067720 0.019169"/>
        <joint name="joint1"/>
        <geom class="visual" type="capsule" fromto="0 0 -0.19 0 0 -0.03" size="0.06"/>
        <body name="link2" quat="1 -1 0 0">
          <inertial mass="0.646926" pos="-0.003141 -0.02872 0.003495"
              fullinertia="0.0079620 2.8110e-2 2.5995e-2 -3.925e-3 1.0254e-2 7.04e-4"/>
          <joint name="joint2" range="-1.7628 1.7628"/>
          <geom class="visual" type="capsule" fromto="0 0 -0.06 0 0 0.06" size="0.06"/>
          <geom class="visual" type="capsule" fromto="0 0 0 0 -0.2 0" size="0.055"/>
          <body name="link3" pos="0 -0.316 0" quat="1 1 0 0">
            <joint name="joint3"/>
            <inertial mass="3.228604" pos="2.7518e-2 3.9252e-2 -6.6502e-2"
                fullinertia="3.7242e-2 3.6155e-2 1.083e-2 -4.761e-3 -1.1396e-2 -1.2805e-2"/>
            <geom class="visual" type="capsule" fromto="0 0 -0.12 0 0 0" size="0.055"/>
            <geom class="visual" type="capsule" fromto="0 0 0 0.0825 0 0" size="0.055"/>
            <body name="link4" pos="0.0825 0 0" quat="1 1 0 0">
              <inertial mass="3.587895" pos="-5.317e-2 1.04419e-1 2.7454e-2"
                  fullinertia="2.5853e-2 1.9552e-2 2.8323e-2 7.796e-3 -1.332e-3 8.641e-3"/>
              <joint name="joint4" range="-3.0718 -0.0698"/>
              <geom class="visual" type="capsule" fromto="0 0 -0.06 0 0 0.06" size="0.055" material="panda_black"/>
              <geom class="visual" type="capsule" fromto="0 0 0 -0.0825 0.12 0" size="0.05"/>
              <geom class="collision" type="capsule" fromto="0 0 0 -0.0825 0.12 0" size="0.055"/>
              <body name="link5" pos="-0.0825 0.384 0" quat="1 -1 0 0">
                <inertial mass="1.225946" pos="-1.1953e-2 4.1065e-2 -3.8437e-2"
                    fullinertia="3.5549e-2 2.9474e-2 8.627e-3 -2.117e-3 -4.037e-3 2.29e-4"/>
                <joint name="joint5"/>
                <geom class="visual" type="capsule" fromto="0 0 -0.26 0 0 -0.06" size="0.05"/>
                <geom class="visual" type="capsule" fromto="0 0.07 -0.12 0 0.07 -0.03" size="0.035"/>
                <geom class="collision" type="capsule" fromto="0 0 -0.26 0 0 -0.04" size="0.055"/>
                <body name="link6" quat="1 1 0 0">
                  <inertial mass="1.666555" pos="6.0149e-2 -1.4117e-2 -1.0517e-2"
                      fullinertia="1.964e-3 4.354e-3 5.433e-3 1.09e-4 -1.158e-3 3.41e-4"/>
                  <joint name="joint6" range="-0.0175 3.7525"/>
                  <geom class="visual" type="capsule" fromto="0 0 -0.05 0 0 0.02" size="0.05" material="panda_black"/>
                  <geom class="visual" type="capsule" fromto="0 0 0 0.088 0 0" size="0.042"/>
                  <geom class="collision" type="capsule" fromto="0 0 0 0.088 0 0" size="0.05"/>
                  <body name="link7" pos="0.088 0 0" quat="1 1 0 0">
                    <inertial mass="7.35522e-01" pos="1.0517e-2 -4.252e-3 6.1597e-2"
                        fullinertia="1.2516e-2 1.0027e-2 4.815e-3 -4.28e-4 -1.196e-3 -7.41e-4"/>
                    <joint name="joint7"/>
                    <geom class="visual" type="cylinder" fromto="0 0 -0.02 0 0 0.107" size="0.045"/>
                    <geom class="collision" type="cylinder" fromto="0 0 0 0 0 0.107" size="0.048"/>
                    <!-- hand, rotated as Franka's flange-to-hand transform -->
                    <body name="hand" pos="0 0 0.107" quat="0.9238795 0 0 -0.3826834">
                      <inertial mass="0.73" pos="-0.01 0 0.03" diaginertia="0.001 0.0025 0.0017"/>
                      <geom class="visual" type="box" size="0.025 0.09 0.03" pos="0 0 0.03"/>
                      <geom class="visual" type="cylinder" size="0.04 0.006" pos="0 0 0.006" material="panda_black"/>
                      <geom class="collision" type="box" size="0.03 0.095 0.035" pos="0 0 0.03"/>
                      <camera name="wrist_camera" pos="-0.075 0 0.035" xyaxes="-0.89 0 0.45 0 1 0" fovy="62"/>
                      <geom class="visual" type="box" size="0.012 0.02 0.015" pos="-0.065 0 0.03" material="panda_black"/>
                      <!-- STS finger: housing 36 x 26 mm, membrane 0.1215 m from the flange -->
                      <body name="sts_finger" pos="0 0 0.06" quat="0.7071068 0 0 0.7071068">
                        <inertial mass="0.12" pos="0 0 0.03" diaginertia="4e-5 4e-5 2e-5"/>
                        <!-- housing as a back plate and four walls, open at the membrane, so the
                             inner camera sees out through the gel and not the inside of a box -->
                        <geom name="sts_housing" class="visual" type="box" size="0.018 0.013 0.004" pos="0 0 0.004" material="sts_shell"/>
                        <geom class="visual" type="box" size="0.001 0.013 0.026" pos="0.018 0 0.034" material="sts_shell"/>
                        <geom class="visual" type="box" size="0.001 0.013 0.026" pos="-0.018 0 0.034" material="sts_shell"/>
                        <geom class="visual" type="box" size="0.018 0.001 0.026" pos="0 0.013 0.034" material="sts_shell"/>
                        <geom class="visual" type="box" size="0.018 0.001 0.026" pos="0 -0.013 0.034" material="sts_shell"/>
                        <geom class="collision" type="box" size="0.018 0.013 0.026" pos="0 0 0.026"/>
                        <site name="tool" pos="0 0 0.0615" size="0.002" rgba="1 0 0 1" group="4"/>
                        <camera name="sts_camera" pos="0 0 0.031" xyaxes="1 0 0 0 -1 0" fovy="36"/>
                        <body name="sts_pad" pos="0 0 0.0585" gravcomp="1">
                          <inertial mass="0.01" pos="0 0 0" diaginertia="2e-7 2e-7 3e-7"/>
                          <!-- gel: normal 3000 N/m, shear 1500 N/m, twist 0.3 Nm/rad -->
                          <joint name="sts_pad_x" type="slide" axis="1 0 0" range="-0.007 0.007" stiffness="1500" damping="6" armature="0"/>
                          <joint name="sts_pad_y" type="slide" axis="0 1 0" range="-0.007 0.007" stiffness="1500" damping="6" armature="0"/>
                          <joint name="sts_pad_z" type="slide" axis="0 0 1" range="-0.006 0.0005" stiffness="3000" damping="8" armature="0"/>
                          <joint name="sts_pad_twist" type="hinge" axis="0 0 1" range="-0.35 0.35" stiffness="0.3" damping="0.002" armature="0"/>
                          <!-- MuJoCo gives a contact the larger of its two geoms' friction, so the
                               membrane's own value is set below every object's: a contact then
                               has the object's gel-on-material coefficient (glass 1.0, metal 0.8) -->
                          <geom name="sts_membrane" type="box" size="0.017 0.012 0.0015" pos="0 0 0.0015"
                              contype="2" conaffinity="1" condim="4" friction="0.5 0.004 0.0001"
                              solref="0.004 1" solimp="0.95 0.99 0.0005" material="sts_gel" group="1"/>
                        </body>
                      </body>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <motor class="panda" name="tau1" joint="joint1" ctrlrange="-87 87"/>
    <motor class="panda" name="tau2" joint="joint2" ctrlrange="-87 87"/>
    <motor class="panda" name="tau3" joint="joint3" ctrlrange="-87 87"/>
    <motor class="panda" name="tau4" joint="joint4" ctrlrange="-87 87"/>
    <motor class="panda" name="tau5" joint="joint5" ctrlrange="-12 12"/>
    <motor class="panda" name="tau6" joint="joint6" ctrlrange="-12 12"/>
    <motor class="panda" name="tau7" joint="joint7" ctrlrange="-12 12"/>
  </actuator>
</mujoco>
