<?xml version="1.0"?>
<!--
  KUKA youBot arm (5 DoF) with its gripper, arm-only, kinematic model for tristar (issue 4).

  Sources:
    * youbot/youbot_description, branch kinetic-devel, commit 198a33f6a73a3cfa4714456bab5d8c0a0c5fde9d
      (2017-01-13): robots/youbot_arm_only.urdf.xacro, urdf/youbot_arm/{arm,limits}.urdf.xacro,
      urdf/youbot_gripper/{gripper,limits}.urdf.xacro; GPLv3 (package.xml). hydro-devel (dbc8bc9c) has identical
      kinematic numbers; the a2s-institute fork (156d9b91) has the same joint origins, axes and limits.
  Joint origins, axes and limits are copied exactly from the expanded arm-only xacro (arm_link_0 is the root, the
  arm_joint_0 mount on the mobile base, (0.143, 0, 0.046) from base_link, is NOT included). Origin rotations are
  KUKA's calibration offsets (j1 yaw 170 deg, j2 pitch -65 deg, j3 pitch 146 deg, j4 pitch -102.5 deg, j5 yaw
  167.5 deg); j1 and j5 turn about -z, j2..j4 about +y. q = 0 is the folded rest pose at the lower end stops; the
  straight-up "candle" pose is q = (2.967060, 1.134464, -2.548181, 1.788962, 2.923426), where
  arm_link_0 -> arm_link_5 is the pure translation (0.055, 0, 0.535).

  End-effector convention: youbot_description defines NO tool-centre frame. tristar adds the fixed link `tcp` at
  (0, 0, 0.07) in gripper_palm_link (= arm_link_5, axes unchanged, z along the last link). Reason: the finger joint
  frames sit 0.046 m out along arm_link_5 z and the finger pads extend about 0.02-0.03 m beyond them, so 0.07 m is
  about the middle of the pads, where a tool handle is held. It is a project choice, not a KUKA number; a tool held
  elsewhere is expressed by the grasp t_ee_tool (ee = tcp).
  Collision shapes are tristar's own: one cylinder per link along the segment to the next joint (tristar treats a
  cylinder as the capsule of the same segment and radius, which bounds it), radii from the youBot arm outline.
  Visual meshes left out. Link masses (limits.urdf.xacro, "Alu data sheet") are noted as comments.
-->
<robot name="youbot_arm">
  <link name="arm_link_0">
    <!-- mass 0.845 kg -->
    <collision><origin xyz="0 0 0.04" rpy="0 0 0"/><geometry><cylinder radius="0.075" length="0.06"/></geometry></collision>
  </link>
  <link name="arm_link_1">
    <!-- mass 2.412 kg -->
    <collision><origin xyz="0.0165 0 0.0095" rpy="0 1.048392895 0"/><geometry><cylinder radius="0.05" length="0.0380789"/></geometry></collision>
  </link>
  <link name="arm_link_2">
    <!-- mass 1.155 kg -->
    <collision><origin xyz="0 0 0.0775" rpy="0 0 0"/><geometry><cylinder radius="0.04" length="0.155"/></geometry></collision>
  </link>
  <link name="arm_link_3">
    <!-- mass 0.934 kg -->
    <collision><origin xyz="0 0 0.0675" rpy="0 0 0"/><geometry><cylinder radius="0.035" length="0.135"/></geometry></collision>
  </link>
  <link name="arm_link_4">
    <!-- mass 0.877 kg -->
    <collision><origin xyz="-0.001 0 0.065" rpy="0 0.015383402 3.141592654"/><geometry><cylinder radius="0.03" length="0.130015"/></geometry></collision>
  </link>
  <link name="arm_link_5">
    <!-- mass 0.251 kg -->
  </link>
  <link name="gripper_palm_link">
    <!-- the box bounds the palm and the open fingers -->
    <collision><origin xyz="0 0 0.045" rpy="0 0 0"/><geometry><box size="0.04 0.09 0.09"/></geometry></collision>
  </link>
  <link name="gripper_finger_link_l"/>
  <link name="gripper_finger_link_r"/>
  <link name="tcp"/>

  <joint name="arm_joint_1" type="revolute">
    <parent link="arm_link_0"/>
    <child link="arm_link_1"/>
    <origin xyz="0.024 0 0.096" rpy="0 0 2.9670597283903604"/>
    <axis xyz="0 0 -1"/>
    <limit lower="0" upper="5.899212871740834" effort="9.5" velocity="1.5707963267948966"/>
  </joint>
  <joint name="arm_joint_2" type="revolute">
    <parent link="arm_link_1"/>
    <child link="arm_link_2"/>
    <origin xyz="0.033 0 0.019" rpy="0 -1.1344640137963142 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="2.705260340591211" effort="9.5" velocity="1.5707963267948966"/>
  </joint>
  <joint name="arm_joint_3" type="revolute">
    <parent link="arm_link_2"/>
    <child link="arm_link_3"/>
    <origin xyz="0.000 0.000 0.155" rpy="0 2.548180707911721 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-5.183627878423159" upper="0" effort="6" velocity="1.5707963267948966"/>
  </joint>
  <joint name="arm_joint_4" type="revolute">
    <parent link="arm_link_3"/>
    <child link="arm_link_4"/>
    <origin xyz="0.000 0.000 0.135" rpy="0 -1.7889624832941877 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="3.5779249665883754" effort="2" velocity="1.5707963267948966"/>
  </joint>
  <joint name="arm_joint_5" type="revolute">
    <parent link="arm_link_4"/>
    <child link="arm_link_5"/>
    <origin xyz="-0.002 0 0.130" rpy="0 0 2.9234264970905017"/>
    <axis xyz="0 0 -1"/>
    <limit lower="0" upper="5.8468529941810035" effort="1" velocity="1.5707963267948966"/>
  </joint>
  <joint name="gripper_palm_joint" type="fixed">
    <parent link="arm_link_5"/>
    <child link="gripper_palm_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <joint name="gripper_finger_joint_l" type="prismatic">
    <parent link="gripper_palm_link"/>
    <child link="gripper_finger_link_l"/>
    <origin xyz="0.004 0.008 0.046" rpy="0 0 3.141592653589793"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0" upper="0.0115" effort="1" velocity="0.1"/>
  </joint>
  <joint name="gripper_finger_joint_r" type="prismatic">
    <parent link="gripper_palm_link"/>
    <child link="gripper_finger_link_r"/>
    <origin xyz="0.004 -0.008 0.046" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0" upper="0.0115" effort="1" velocity="0.1"/>
  </joint>
  <joint name="tcp_joint" type="fixed">
    <parent link="gripper_palm_link"/>
    <child link="tcp"/>
    <origin xyz="0 0 0.07" rpy="0 0 0"/>
  </joint>
</robot>
