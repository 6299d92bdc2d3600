<?xml version="1.0"?>
<!--
  Rethink Robotics Baxter, left arm from the base to the gripper, kinematic model for tristar (issue 4).

  Sources:
    * RethinkRobotics/baxter_common, branch master, commit 6c4b0f375fe4e356a3b12df26ef7c0d5e58df86e (2015-12-30):
      baxter_description/urdf/baxter.urdf.xacro -> baxter_base/baxter_base.urdf.xacro,
      left_end_effector.urdf.xacro, rethink_ee_description/urdf/electric_gripper/*; BSD-3-Clause,
      Copyright (c) 2013-2015 Rethink Robotics. kinetic-devel (eabdaba4) gives the same arm numbers.
  Joint origins, axes and limits are copied exactly from the expanded xacro (left_* rows). The right arm is the
  mirror image (mount at y = -0.219645, yaw -0.7854); it is not part of this file.

  End-effector convention: ELECTRIC GRIPPER (the xacro default: extended_narrow fingers in slot 2, paddle tips).
    left_hand -> left_gripper_base = (0, 0, 0.025); left_gripper_base -> left_gripper ("endpoint") =
    (0, 0, 0.1327) = finger length 0.1127 + 0.02. So left_hand -> left_gripper = 0.1577 m.
    Baxter has three conventions in the wild: this one (xacro default), the null gripper (gripper_base =
    endpoint = left_hand), and the deprecated pre-built baxter.urdf (gripper_base = hand, endpoint = +0.025 m).
    tristar uses left_gripper of the electric gripper because that is the gripper the xacro ships and the frame
    between the fingertips where a tool is held; a different hand is expressed by choosing left_hand as tip.
    At q = 0: base -> left_gripper = (0.908972, 1.103976, 0.320976), base -> left_hand = (0.797462, 0.992465,
    0.320976).
  The finger joints (prismatic, off the base->gripper chain) are kept for completeness. torso_t0 (base -> torso)
  is a fixed identity joint in the original (it carries a limit tag there); pedestal is left out.
  Collision shapes are tristar's own: one cylinder per link along the segment to the next joint (tristar treats a
  cylinder as the capsule of the same segment and radius, which bounds it), radii from Baxter's outline
  (shoulder about 0.15 m across, forearm about 0.1 m); the torso is a vertical capsule. Visual meshes left out.
  Link masses (expanded xacro) are noted as comments; no inertial data (kinematics only).
-->
<robot name="baxter_left_arm">
  <link name="base">
    <collision><origin xyz="-0.04 0 -0.15" rpy="0 0 0"/><geometry><cylinder radius="0.16" length="0.6"/></geometry></collision>
  </link>
  <link name="torso"/>
  <link name="left_arm_mount"/>
  <link name="left_upper_shoulder">
    <!-- mass 5.70044 kg -->
    <collision><origin xyz="0.0345 0 0.135175" rpy="0 0.249889959 0"/><geometry><cylinder radius="0.075" length="0.279016"/></geometry></collision>
  </link>
  <link name="left_lower_shoulder">
    <!-- mass 3.22698 kg -->
    <collision><origin xyz="0.051 0 0" rpy="0 1.570796327 0"/><geometry><cylinder radius="0.07" length="0.102"/></geometry></collision>
  </link>
  <link name="left_upper_elbow">
    <!-- mass 4.31272 kg -->
    <collision><origin xyz="0.0345 0 0.13121" rpy="0 0.257117374 0"/><geometry><cylinder radius="0.065" length="0.27134"/></geometry></collision>
  </link>
  <link name="left_lower_elbow">
    <!-- mass 2.07206 kg -->
    <collision><origin xyz="0.051795 0 0" rpy="0 1.570796327 0"/><geometry><cylinder radius="0.06" length="0.10359"/></geometry></collision>
  </link>
  <link name="left_upper_forearm">
    <!-- mass 2.24665 kg -->
    <collision><origin xyz="0.005 0 0.13535" rpy="0 0.036924473 0"/><geometry><cylinder radius="0.055" length="0.270885"/></geometry></collision>
  </link>
  <link name="left_lower_forearm">
    <!-- mass 1.60979 kg -->
    <collision><origin xyz="0.0579875 0 0" rpy="0 1.570796327 0"/><geometry><cylinder radius="0.05" length="0.115975"/></geometry></collision>
  </link>
  <link name="left_wrist">
    <!-- mass 0.35093 kg -->
    <collision><origin xyz="0 0 0.056775" rpy="0 0 0"/><geometry><cylinder radius="0.045" length="0.11355"/></geometry></collision>
  </link>
  <link name="left_hand">
    <!-- mass 0.19125 kg -->
    <collision><origin xyz="0 0 0.0125" rpy="0 0 0"/><geometry><cylinder radius="0.045" length="0.025"/></geometry></collision>
  </link>
  <link name="left_hand_camera"/>
  <link name="left_hand_camera_axis"/>
  <link name="left_hand_range"/>
  <link name="left_hand_accelerometer"/>
  <link name="left_gripper_base">
    <!-- mass 0.3 kg; the box bounds the open electric gripper with extended_narrow fingers -->
    <collision><origin xyz="0 0 0.065" rpy="0 0 0"/><geometry><box size="0.03 0.09 0.13"/></geometry></collision>
  </link>
  <link name="left_gripper"/>
  <link name="l_gripper_l_finger"/>
  <link name="l_gripper_r_finger"/>

  <joint name="torso_t0" type="fixed">
    <parent link="base"/>
    <child link="torso"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <joint name="left_torso_arm_mount" type="fixed">
    <parent link="torso"/>
    <child link="left_arm_mount"/>
    <origin xyz="0.024645 0.219645 0.118588" rpy="0 0 0.7854"/>
  </joint>
  <joint name="left_s0" type="revolute">
    <parent link="left_arm_mount"/>
    <child link="left_upper_shoulder"/>
    <origin xyz="0.055695 0 0.011038" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.70167993878" upper="1.70167993878" effort="50.0" velocity="1.5"/>
  </joint>
  <joint name="left_s1" type="revolute">
    <parent link="left_upper_shoulder"/>
    <child link="left_lower_shoulder"/>
    <origin xyz="0.069 0 0.27035" rpy="-1.57079632679 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.147" upper="1.047" effort="50.0" velocity="1.5"/>
  </joint>
  <joint name="left_e0" type="revolute">
    <parent link="left_lower_shoulder"/>
    <child link="left_upper_elbow"/>
    <origin xyz="0.102 0 0" rpy="1.57079632679 0 1.57079632679"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.05417993878" upper="3.05417993878" effort="50.0" velocity="1.5"/>
  </joint>
  <joint name="left_e1" type="revolute">
    <parent link="left_upper_elbow"/>
    <child link="left_lower_elbow"/>
    <origin xyz="0.069 0 0.26242" rpy="-1.57079632679 -1.57079632679 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.05" upper="2.618" effort="50.0" velocity="1.5"/>
  </joint>
  <joint name="left_w0" type="revolute">
    <parent link="left_lower_elbow"/>
    <child link="left_upper_forearm"/>
    <origin xyz="0.10359 0 0" rpy="1.57079632679 0 1.57079632679"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.059" upper="3.059" effort="15.0" velocity="4.0"/>
  </joint>
  <joint name="left_w1" type="revolute">
    <parent link="left_upper_forearm"/>
    <child link="left_lower_forearm"/>
    <origin xyz="0.01 0 0.2707" rpy="-1.57079632679 -1.57079632679 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.57079632679" upper="2.094" effort="15.0" velocity="4.0"/>
  </joint>
  <joint name="left_w2" type="revolute">
    <parent link="left_lower_forearm"/>
    <child link="left_wrist"/>
    <origin xyz="0.115975 0 0" rpy="1.57079632679 0 1.57079632679"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.059" upper="3.059" effort="15.0" velocity="4.0"/>
  </joint>
  <joint name="left_hand" type="fixed">
    <parent link="left_wrist"/>
    <child link="left_hand"/>
    <origin xyz="0 0 0.11355" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <joint name="left_hand_camera" type="fixed">
    <parent link="left_hand"/>
    <child link="left_hand_camera"/>
    <origin xyz="0.03825 0.012 0.015355" rpy="0 0 -1.57079633"/>
  </joint>
  <joint name="left_hand_camera_axis" type="fixed">
    <parent link="left_hand"/>
    <child link="left_hand_camera_axis"/>
    <origin xyz="0.03825 0.012 0.015355" rpy="0 0 0"/>
  </joint>
  <joint name="left_hand_range" type="fixed">
    <parent link="left_hand"/>
    <child link="left_hand_range"/>
    <origin xyz="0.032 -0.020245 0.0288" rpy="0 -1.57079632679 -1.57079632679"/>
  </joint>
  <joint name="left_hand_accelerometer" type="fixed">
    <parent link="left_hand"/>
    <child link="left_hand_accelerometer"/>
    <origin xyz="0.00198 0.000133 -0.0146" rpy="0 0 0"/>
  </joint>
  <joint name="left_gripper_base" type="fixed">
    <parent link="left_hand"/>
    <child link="left_gripper_base"/>
    <origin xyz="0 0 0.025" rpy="0 0 0"/>
  </joint>
  <joint name="left_endpoint" type="fixed">
    <parent link="left_gripper_base"/>
    <child link="left_gripper"/>
    <origin xyz="0 0 0.13269999999999998" rpy="0 0 0"/>
  </joint>
  <joint name="l_gripper_l_finger_joint" type="prismatic">
    <parent link="left_gripper_base"/>
    <child link="l_gripper_l_finger"/>
    <origin xyz="0.0 -0.0014999999999999996 0.02" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.0" upper="0.020833" effort="20.0" velocity="5.0"/>
  </joint>
  <joint name="l_gripper_r_finger_joint" type="prismatic">
    <parent link="left_gripper_base"/>
    <child link="l_gripper_r_finger"/>
    <origin xyz="0.0 0.0014999999999999996 0.02" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.020833" upper="0.0" effort="20.0" velocity="5.0"/>
  </joint>
</robot>
