<!--
  UR5e-class arm with a parallel-jaw gripper of Robotiq 2F-85 class, a wrist F/T sensor and
  a TCP site. This one file is the robot description: MuJoCo loads it (and the scene is added
  around it), and the controller's pinocchio model is built from it (pin.buildModelFromMJCF).

  Kinematics, joint limits, masses and inertias follow the UR5e URDF of airo-models
  (d1 = 0.1625, a2 = -0.425, a3 = -0.3922, d4 = 0.1333, d5 = 0.0997, d6 = 0.0996 m); the
  link and gripper geometry are simple primitives. The base sits on the table (z = 0) at the
  origin; body "shoulder_link" carries the URDF's pi rotation about z between base_link
  (x forward) and the UR controller's internal frame (on a jointed body: pinocchio's MJCF
  parser drops the orientation of a joint-less body).

  Gripper: two fingers on slide joints coupled by an equality (one degree of freedom);
  finger_left_joint q in [0, 0.0425] m is half the jaw opening (85 mm stroke). Frames of the
  TCP site: z = approach (out of the gripper), y = pinch (the fingers close along ±y),
  x = y × z. Finger joint damping (200 N·s/m, integrated implicitly) sets the closing speed:
  about 0.1 m/s per finger at a 20 N grip. The finger joints carry the gearbox's reflected
  inertia (armature 0.1 kg): with the bare 0.06 kg of a finger the damping removed in one
  2 ms step ~7 times the finger's momentum (h·d/m ≈ 6.7), which the contact solver does not
  see (it works with the undamped inertia), so a finger squeezing a face it met at an angle
  (hex corners, a handle turned by a few degrees) sank 0.6 mm in, was pushed out, lost the
  contact and snapped back in: a 1.4 mm, 25 Hz chatter of the jaw width. With h·d/m ≈ 2.7
  the ripple is < 0.03 mm. The F/T sensor site "ft_sensor"
  sits at the flange, in the gripper body, measuring what the wrist transmits to the tool.

  Fingers: a flat grip face (box "finger_*_pad", 45.5 mm) ending in a rounded fingertip
  (capsule "finger_*_tip" along the pad's width, r = 4.5 mm, its inner side 1 mm behind the
  grip face so that a grasped object touches the face only: two contacts with different
  normals on one finger made the fingers chatter); the fingertips end 15 mm below the TCP.
  A flat box end would rest on two edges and rock from one to the other while it slides
  (the contact opens and closes); a rounded tip keeps one smooth contact line.
  Fingertip-table contacts get their own parameters (world.FINGERTIP_TABLE_CONTACT).
-->
<mujoco model="ur5e_gripper">
  <compiler angle="radian" autolimits="true"/>
  <worldbody>
    <body name="base">
      <geom name="base_geom" type="cylinder" size="0.075 0.045" pos="0 0 0.045"
            rgba="0.25 0.25 0.28 1" contype="2" conaffinity="1" mass="4.0"/>
      <body name="shoulder_link" pos="0 0 0.1625" quat="0 0 0 1">
        <inertial pos="0 0 0" mass="3.7" diaginertia="0.010267495893 0.010267495893 0.00666"/>
        <joint name="shoulder_pan_joint" axis="0 0 1" range="-6.283185307179586 6.283185307179586"
               armature="0.1" damping="0.5"/>
        <geom name="shoulder_geom" type="cylinder" size="0.06 0.07" pos="0 0 -0.02"
              rgba="0.55 0.7 0.85 1" contype="2" conaffinity="1" mass="0"/>
        <body name="upper_arm_link" quat="0.7071067811865476 0.7071067811865476 0 0">
          <inertial pos="-0.2125 0 0.138" mass="8.393"
                    diaginertia="0.0151074 0.1338857818623325 0.1338857818623325"/>
          <joint name="shoulder_lift_joint" axis="0 0 1"
                 range="-6.283185307179586 6.283185307179586" armature="0.1" damping="0.5"/>
          <geom name="upper_arm_joint_geom" type="cylinder" size="0.06 0.07" pos="0 0 0.09"
                rgba="0.55 0.7 0.85 1" contype="2" conaffinity="1" mass="0"/>
          <geom name="upper_arm_geom" type="capsule" size="0.05" fromto="-0.05 0 0.138 -0.375 0 0.138"
                rgba="0.75 0.75 0.78 1" contype="2" conaffinity="1" mass="0"/>
          <body name="forearm_link" pos="-0.425 0 0">
            <inertial pos="-0.1961 0 0.007" mass="2.275"
                      diaginertia="0.004095 0.031209355099586295 0.031209355099586295"/>
            <joint name="elbow_joint" axis="0 0 1" range="-3.141592653589793 3.141592653589793"
                   armature="0.1" damping="0.5"/>
            <geom name="elbow_geom" type="cylinder" size="0.05 0.07" pos="0 0 0.07"
                  rgba="0.55 0.7 0.85 1" contype="2" conaffinity="1" mass="0"/>
            <geom name="forearm_geom" type="capsule" size="0.04" fromto="-0.05 0 0.007 -0.35 0 0.007"
                  rgba="0.75 0.75 0.78 1" contype="2" conaffinity="1" mass="0"/>
            <body name="wrist_1_link" pos="-0.3922 0 0.1333">
              <inertial pos="0 0 0" mass="1.219"
                        diaginertia="0.0025598989760400002 0.0025598989760400002 0.0021942"/>
              <joint name="wrist_1_joint" axis="0 0 1"
                     range="-6.283185307179586 6.283185307179586" armature="0.1" damping="0.2"/>
              <geom name="wrist_1_geom" type="cylinder" size="0.042 0.06" pos="0 0 -0.065"
                    rgba="0.55 0.7 0.85 1" contype="2" conaffinity="1" mass="0"/>
              <body name="wrist_2_link" pos="0 -0.0997 0" quat="0.7071067811865476 0.7071067811865476 0 0">
                <inertial pos="0 0 0" mass="1.219"
                          diaginertia="0.0025598989760400002 0.0025598989760400002 0.0021942"/>
                <joint name="wrist_2_joint" axis="0 0 1"
                       range="-6.283185307179586 6.283185307179586" armature="0.1" damping="0.2"/>
                <geom name="wrist_2_geom" type="cylinder" size="0.042 0.055" pos="0 0 -0.045"
                      rgba="0.55 0.7 0.85 1" contype="2" conaffinity="1" mass="0"/>
                <body name="wrist_3_link" pos="0 0.0996 0" quat="0.7071067811865476 -0.7071067811865476 0 0">
                  <inertial pos="0 0 -0.0229" mass="0.1879"
                            diaginertia="9.890410052167731e-05 9.890410052167731e-05 0.0001321171875"/>
                  <joint name="wrist_3_joint" axis="0 0 1"
                         range="-6.283185307179586 6.283185307179586" armature="0.1" damping="0.2"/>
                  <geom name="wrist_3_geom" type="cylinder" size="0.04 0.02" pos="0 0 -0.02"
                        rgba="0.3 0.3 0.32 1" contype="2" conaffinity="1" mass="0"/>
                  <site name="flange" pos="0 0 0"/>
                  <body name="gripper" pos="0 0 0">
                    <inertial pos="0 0 0.055" mass="0.8" diaginertia="0.0012 0.0010 0.0006"/>
                    <site name="ft_sensor" pos="0 0 0" size="0.01"/>
                    <site name="tool_mount" pos="0 0 0.135" size="0.005"/>
                    <site name="tcp" pos="0 0 0.135" size="0.005" rgba="1 0 0 0.5"/>
                    <geom name="coupling_geom" type="cylinder" size="0.038 0.015" pos="0 0 0.015"
                          rgba="0.15 0.15 0.15 1" contype="2" conaffinity="1" mass="0"/>
                    <geom name="palm_geom" type="box" size="0.03 0.055 0.035" pos="0 0 0.065"
                          rgba="0.15 0.15 0.15 1" contype="2" conaffinity="1" mass="0"/>
                    <body name="finger_left" pos="0 0 0.1">
                      <inertial pos="0 0.006 0.025" mass="0.05" diaginertia="1.2e-5 1.2e-5 3e-6"/>
                      <joint name="finger_left_joint" type="slide" axis="0 1 0" range="0 0.0425"
                             armature="0.1" damping="200" solreflimit="0.004 1"/>
                      <geom name="finger_left_pad" type="box" size="0.011 0.005 0.02275"
                            pos="0 0.005 0.02275" rgba="0.2 0.2 0.2 1" contype="2" conaffinity="1"
                            condim="4" friction="1.2 0.02 0.001" solref="0.004 1"
                            solimp="0.95 0.99 0.001" mass="0"/>
                      <geom name="finger_left_tip" type="capsule" size="0.0045 0.0065"
                            pos="0 0.0055 0.0455" quat="0.70710678 0 0.70710678 0"
                            rgba="0.2 0.2 0.2 1" contype="2" conaffinity="1" condim="4"
                            friction="1.2 0.02 0.001" solref="0.004 1" solimp="0.95 0.99 0.001"
                            mass="0"/>
                    </body>
                    <body name="finger_right" pos="0 0 0.1">
                      <inertial pos="0 -0.006 0.025" mass="0.05" diaginertia="1.2e-5 1.2e-5 3e-6"/>
                      <joint name="finger_right_joint" type="slide" axis="0 -1 0" range="0 0.0425"
                             armature="0.1" damping="200" solreflimit="0.004 1"/>
                      <geom name="finger_right_pad" type="box" size="0.011 0.005 0.02275"
                            pos="0 -0.005 0.02275" rgba="0.2 0.2 0.2 1" contype="2" conaffinity="1"
                            condim="4" friction="1.2 0.02 0.001" solref="0.004 1"
                            solimp="0.95 0.99 0.001" mass="0"/>
                      <geom name="finger_right_tip" type="capsule" size="0.0045 0.0065"
                            pos="0 -0.0055 0.0455" quat="0.70710678 0 0.70710678 0"
                            rgba="0.2 0.2 0.2 1" contype="2" conaffinity="1" condim="4"
                            friction="1.2 0.02 0.001" solref="0.004 1" solimp="0.95 0.99 0.001"
                            mass="0"/>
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

  <equality>
    <joint name="finger_coupling" joint1="finger_right_joint" joint2="finger_left_joint"
           polycoef="0 1 0 0 0" solref="0.004 1" solimp="0.99 0.999 0.001"/>
  </equality>

  <actuator>
    <motor name="shoulder_pan_motor" joint="shoulder_pan_joint" ctrlrange="-150 150" ctrllimited="true"/>
    <motor name="shoulder_lift_motor" joint="shoulder_lift_joint" ctrlrange="-150 150" ctrllimited="true"/>
    <motor name="elbow_motor" joint="elbow_joint" ctrlrange="-150 150" ctrllimited="true"/>
    <motor name="wrist_1_motor" joint="wrist_1_joint" ctrlrange="-28 28" ctrllimited="true"/>
    <motor name="wrist_2_motor" joint="wrist_2_joint" ctrlrange="-28 28" ctrllimited="true"/>
    <motor name="wrist_3_motor" joint="wrist_3_joint" ctrlrange="-28 28" ctrllimited="true"/>
    <motor name="gripper_motor" joint="finger_left_joint" ctrlrange="-250 250" ctrllimited="true"/>
  </actuator>

  <sensor>
    <force name="wrist_force" site="ft_sensor"/>
    <torque name="wrist_torque" site="ft_sensor"/>
  </sensor>
</mujoco>
