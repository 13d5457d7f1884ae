<!--
  Franka Emika Panda arm with Franka Hand, written for fwmg from published parameters only
  (no meshes). Every number is sourced in README.md next to this file.

  Frames: link i is placed by Franka's modified (Craig) DH parameters, body pos = (a_{i-1},
  -sin(alpha_{i-1}) d_i, cos(alpha_{i-1}) d_i), body quat = RotX(alpha_{i-1}); the joint axis is
  the body z axis. The hand sits on the flange (0.107 m along link7 z), rotated -45 deg about z.
  Site `tcp`: between the fingertip pads, 0.1034 m from the flange; its z axis is the approach
  direction (out of the hand), its y axis the finger closing direction.

  Collision: primitive geoms (class `collision`, group 3), contype 2 and conaffinity 7: the arm
  collides with the world, objects, another arm (re-bitted to 4 by the scene) and itself. As on
  the real robot, links joined directly by a joint do not collide: MuJoCo's parent-child filter
  does that for links 1..7, hand and fingers, and an explicit exclude for link0-link1 (link0 is
  welded to the world, which the filter leaves out); the two fingers may touch each other.
  Link7's flange cylinder starts 5 cm above joint 7 so that it clears link5's joint-6 housing at
  every joint-6 angle (the housing is round about joint 6's axis).
  Visual: primitive geoms (class `visual`, group 2), coloured like the real arm.
  Actuators: 7 torque motors (ctrlrange = forcerange = torque limit), one position actuator on
  the finger tendon `gripper_width` (ctrl = commanded opening between the pads in metres).
-->
<mujoco model="panda">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002" integrator="implicitfast" cone="elliptic" impratio="10">
    <flag multiccd="enable"/>
  </option>

  <default>
    <default class="panda">
      <joint axis="0 0 1" armature="0.1" damping="1.0"/>
      <motor ctrllimited="true" forcelimited="true"/>
      <default class="visual">
        <geom group="2" contype="0" conaffinity="0" density="0" material="white"/>
      </default>
      <default class="collision">
        <geom group="3" contype="2" conaffinity="7" density="0" rgba="0.5 0.6 0.7 0.3"/>
        <default class="pad">
          <geom type="box" condim="4" friction="1.5 0.005 0.0001" solref="0.004 1"
            solimp="0.95 0.99 0.001" priority="1" rgba="0.2 0.2 0.2 1"/>
        </default>
      </default>
      <default class="finger">
        <joint type="slide" axis="0 1 0" range="0 0.04" armature="0.5" damping="500"/>
      </default>
    </default>
  </default>

  <asset>
    <material name="white" rgba="0.95 0.95 0.95 1"/>
    <material name="off_white" rgba="0.9 0.9 0.88 1"/>
    <material name="black" rgba="0.15 0.15 0.15 1"/>
    <material name="dark" rgba="0.25 0.25 0.27 1"/>
  </asset>

  <worldbody>
    <body name="link0" childclass="panda">
      <inertial mass="0.629769" pos="-0.041018 -0.00014 0.049974"
        fullinertia="0.00315 0.00388 0.004285 8.2904e-07 0.00015 8.2299e-06"/>
      <geom class="visual" type="cylinder" pos="0 0 0.07" size="0.07 0.07"/>
      <geom class="visual" type="box" pos="-0.075 0 0.05" size="0.06 0.07 0.05" material="off_white"/>
      <geom class="visual" type="cylinder" pos="0 0 0.003" size="0.11 0.003" material="black"/>
      <geom class="collision" type="cylinder" pos="0 0 0.07" size="0.075 0.07"/>
      <geom class="collision" type="box" pos="-0.075 0 0.05" size="0.065 0.075 0.05"/>

      <body name="link1" pos="0 0 0.333">
        <inertial mass="4.970684" pos="0.003875 0.002081 -0.04762"
          fullinertia="0.70337 0.70661 0.009117 -0.000139 0.006772 0.019169"/>
        <joint name="joint1" range="-2.8973 2.8973"/>
        <geom class="visual" type="capsule" fromto="0 0 -0.19 0 0 -0.02" size="0.062"/>
        <geom class="visual" type="cylinder" fromto="0 -0.065 0 0 0.065 0" size="0.062"/>
        <geom class="collision" type="capsule" fromto="0 0 -0.19 0 0 -0.02" size="0.066"/>
        <geom class="collision" type="cylinder" fromto="0 -0.068 0 0 0.068 0" size="0.066"/>

        <body name="link2" quat="0.7071068 -0.7071068 0 0">
          <inertial mass="0.646926" pos="-0.003141 -0.02872 0.003495"
            fullinertia="0.007962 0.02811 0.025995 -0.003925 0.010254 0.000704"/>
          <joint name="joint2" range="-1.7628 1.7628"/>
          <geom class="visual" type="capsule" fromto="0 -0.02 0 0 -0.19 0" size="0.062"/>
          <geom class="visual" type="cylinder" fromto="0 0 -0.065 0 0 0.065" size="0.062"/>
          <geom class="collision" type="capsule" fromto="0 -0.02 0 0 -0.19 0" size="0.066"/>
          <geom class="collision" type="cylinder" fromto="0 0 -0.068 0 0 0.068" size="0.066"/>

          <body name="link3" pos="0 -0.316 0" quat="0.7071068 0.7071068 0 0">
            <inertial mass="3.228604" pos="0.027518 0.039252 -0.066502"
              fullinertia="0.037242 0.036155 0.01083 -0.004761 -0.011396 -0.012805"/>
            <joint name="joint3" range="-2.8973 2.8973"/>
            <geom class="visual" type="capsule" fromto="0 0 -0.13 0 0 -0.02" size="0.058"/>
            <geom class="visual" type="capsule" fromto="0 0 -0.02 0.0825 0 0" size="0.055"/>
            <geom class="visual" type="cylinder" fromto="0.0825 -0.06 0 0.0825 0.06 0" size="0.055"
              material="off_white"/>
            <geom class="collision" type="capsule" fromto="0 0 -0.13 0 0 -0.02" size="0.062"/>
            <geom class="collision" type="capsule" fromto="0 0 -0.02 0.0825 0 0" size="0.058"/>
            <geom class="collision" type="cylinder" fromto="0.0825 -0.062 0 0.0825 0.062 0"
              size="0.058"/>

            <body name="link4" pos="0.0825 0 0" quat="0.7071068 0.7071068 0 0">
              <inertial mass="3.587895" pos="-0.05317 0.104419 0.027454"
                fullinertia="0.025853 0.019552 0.028323 0.007796 -0.001332 0.008641"/>
              <joint name="joint4" range="-3.0718 -0.0698"/>
              <geom class="visual" type="capsule" fromto="0 0 0 -0.0825 0.09 0" size="0.055"/>
              <geom class="visual" type="cylinder" fromto="-0.0825 0.09 0 -0.0825 0.15 0"
                size="0.055" material="off_white"/>
              <geom class="collision" type="capsule" fromto="0 0 0 -0.0825 0.09 0" size="0.058"/>

              <body name="link5" pos="-0.0825 0.384 0" quat="0.7071068 -0.7071068 0 0">
                <inertial mass="1.225946" pos="-0.011953 0.041065 -0.038437"
                  fullinertia="0.035549 0.029474 0.008627 -0.002117 -0.004037 0.000229"/>
                <joint name="joint5" range="-2.8973 2.8973"/>
                <geom class="visual" type="capsule" fromto="0 0 -0.24 0 0 -0.1" size="0.052"/>
                <geom class="visual" type="box" pos="0 0.06 -0.14" size="0.03 0.03 0.08"/>
                <geom class="visual" type="capsule" fromto="0 0 -0.1 0 0 -0.02" size="0.06"/>
                <geom class="visual" type="cylinder" fromto="0 -0.06 0 0 0.06 0" size="0.06"
                  material="off_white"/>
                <geom class="collision" type="capsule" fromto="0 0 -0.26 0 0 -0.1" size="0.056"/>
                <geom class="collision" type="box" pos="0 0.06 -0.14" size="0.033 0.033 0.085"/>
                <geom class="collision" type="capsule" fromto="0 0 -0.1 0 0 -0.02" size="0.063"/>
                <geom class="collision" type="cylinder" fromto="0 -0.063 0 0 0.063 0" size="0.063"/>

                <body name="link6" quat="0.7071068 0.7071068 0 0">
                  <inertial mass="1.666555" pos="0.060149 -0.014117 -0.010517"
                    fullinertia="0.001964 0.004354 0.005433 0.000109 -0.001158 0.000341"/>
                  <joint name="joint6" range="-0.0175 3.7525"/>
                  <geom class="visual" type="capsule" fromto="0 0 -0.02 0.088 0 -0.02" size="0.05"/>
                  <geom class="visual" type="cylinder" fromto="0.088 0.055 0 0.088 -0.045 0"
                    size="0.05" material="black"/>
                  <geom class="collision" type="capsule" fromto="0 0 -0.02 0.088 0 -0.02"
                    size="0.053"/>
                  <geom class="collision" type="cylinder" fromto="0.088 0.058 0 0.088 -0.045 0"
                    size="0.053"/>

                  <body name="link7" pos="0.088 0 0" quat="0.7071068 0.7071068 0 0">
                    <inertial mass="0.735522" pos="0.010517 -0.004252 0.061597"
                      fullinertia="0.012516 0.010027 0.004815 -0.000428 -0.001196 -0.000741"/>
                    <joint name="joint7" range="-2.8973 2.8973"/>
                    <geom class="visual" type="cylinder" fromto="0 0 0.045 0 0 0.1" size="0.045"
                      material="off_white"/>
                    <geom class="visual" type="cylinder" fromto="0 0 0.1 0 0 0.107" size="0.032"
                      material="black"/>
                    <geom class="collision" type="cylinder" fromto="0 0 0.05 0 0 0.107"
                      size="0.047"/>
                    <site name="flange" pos="0 0 0.107" size="0.005" group="4"/>

                    <body name="hand" pos="0 0 0.107" quat="0.9238795 0 0 -0.3826834">
                      <inertial mass="0.73" pos="-0.01 0 0.03" diaginertia="0.001 0.0025 0.0017"/>
                      <geom class="visual" type="cylinder" pos="0 0 0.005" size="0.032 0.005"
                        material="black"/>
                      <geom class="visual" type="box" pos="0 0 0.032" size="0.023 0.1 0.022"/>
                      <geom class="visual" type="box" pos="0 0 0.0555" size="0.023 0.085 0.0025"
                        material="black"/>
                      <geom class="collision" type="box" pos="0 0 0.031" size="0.025 0.102 0.027"/>
                      <site name="tcp" pos="0 0 0.1034" size="0.006" rgba="1 0.2 0.2 1" group="4"/>

                      <body name="left_finger" pos="0 0 0.0584">
                        <inertial mass="0.015" pos="0 0.012 0.027"
                          diaginertia="2.375e-06 2.375e-06 7.5e-07"/>
                        <joint name="finger_joint1" class="finger"/>
                        <geom class="visual" type="box" pos="0 0.013 0.022" size="0.0095 0.006 0.022"
                          material="black"/>
                        <geom class="visual" type="box" pos="0 0.0035 0.045"
                          size="0.0085 0.0035 0.0095" material="dark"/>
                        <geom name="left_finger_body" class="collision" type="box"
                          pos="0 0.013 0.022" size="0.0095 0.006 0.022"/>
                        <geom name="left_pad" class="pad" pos="0 0.0035 0.045"
                          size="0.0085 0.0035 0.0095"/>
                      </body>
                      <body name="right_finger" pos="0 0 0.0584" quat="0 0 0 1">
                        <inertial mass="0.015" pos="0 0.012 0.027"
                          diaginertia="2.375e-06 2.375e-06 7.5e-07"/>
                        <joint name="finger_joint2" class="finger"/>
                        <geom class="visual" type="box" pos="0 0.013 0.022" size="0.0095 0.006 0.022"
                          material="black"/>
                        <geom class="visual" type="box" pos="0 0.0035 0.045"
                          size="0.0085 0.0035 0.0095" material="dark"/>
                        <geom name="right_finger_body" class="collision" type="box"
                          pos="0 0.013 0.022" size="0.0095 0.006 0.022"/>
                        <geom name="right_pad" class="pad" pos="0 0.0035 0.045"
                          size="0.0085 0.0035 0.0095"/>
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

  <contact>
    <exclude body1="link0" body2="link1"/>
    <exclude body1="left_finger" body2="right_finger"/>
  </contact>

  <tendon>
    <fixed name="gripper_width">
      <joint joint="finger_joint1" coef="1"/>
      <joint joint="finger_joint2" coef="1"/>
    </fixed>
  </tendon>

  <equality>
    <joint name="finger_coupling" joint1="finger_joint1" joint2="finger_joint2"
      solref="0.005 1" solimp="0.95 0.99 0.001"/>
  </equality>

  <actuator>
    <motor class="panda" name="actuator1" joint="joint1" ctrlrange="-87 87" forcerange="-87 87"/>
    <motor class="panda" name="actuator2" joint="joint2" ctrlrange="-87 87" forcerange="-87 87"/>
    <motor class="panda" name="actuator3" joint="joint3" ctrlrange="-87 87" forcerange="-87 87"/>
    <motor class="panda" name="actuator4" joint="joint4" ctrlrange="-87 87" forcerange="-87 87"/>
    <motor class="panda" name="actuator5" joint="joint5" ctrlrange="-12 12" forcerange="-12 12"/>
    <motor class="panda" name="actuator6" joint="joint6" ctrlrange="-12 12" forcerange="-12 12"/>
    <motor class="panda" name="actuator7" joint="joint7" ctrlrange="-12 12" forcerange="-12 12"/>
    <position name="gripper" tendon="gripper_width" ctrlrange="0 0.08" forcerange="-70 70"
      kp="2000"/>
  </actuator>

  <keyframe>
    <key name="home" qpos="0 -0.785 0 -2.356 0 1.571 0.785 0.04 0.04"
      ctrl="0 0 0 0 0 0 0 0.08"/>
  </keyframe>
</mujoco>
