<?xml version="1.0"?>
<!--
  Universal Robots UR5e, kinematic model for tristar (issue 4).

  Sources:
    * UniversalRobots/Universal_Robots_ROS2_Description, branch rolling (package 2.4.5), commit
      2221ec0f720fb1af99339eb891639b499b62f1da: urdf/ur_macro.xacro, config/ur5e/default_kinematics.yaml
      (calibration hash calib_12788084448423163542), config/ur5e/joint_limits.yaml; BSD-3-Clause.
    * ros-industrial/universal_robot, noetic-devel, commit a7a2c5459b9702ba8b07ebf35f0134159e50e680
      (ur_kinematics/src/ur_kin.cpp DH constants, identical joint values); BSD.
  Joint origins, axes and limits are copied exactly from the expanded ROS 2 description (ur_type:=ur5e),
  including the calibration residues (-2.04e-11 m offsets, roll 1.570796327).

  Frames:
    * base_link: the mounting frame (ROS convention); base_link_inertia = base_link rotated pi about z.
    * base: the controller / DH base frame (base_link rotated pi about z). At q = 0, base -> tool0 is
      (-0.8172, -0.2329, 0.0628) and base_link -> tool0 is (0.8172, 0.2329, 0.0628).
    * flange, tool0: the tool flange. tool0 is the end-effector frame tristar uses for this arm: it is UR's own
      tool flange convention (z out of the flange along the wrist_3 axis), the net wrist_3_link -> tool0 transform
      is the identity, and the gripper and tool are expressed by the grasp t_ee_tool (ee = tool0), so no gripper
      geometry is baked into the arm model.
  Collision shapes are tristar's own: one cylinder per link (tristar treats a cylinder as the capsule of the same
  segment and radius, which bounds it), sized from the UR5e outline (tubes of about 0.09-0.12 m diameter, joint
  housings of about 0.09-0.12 m). Visual meshes are left out. Link masses from physical_parameters.yaml are noted as comments; no
  inertial data (this model is for kinematics only).
-->
<robot name="ur5e">
  <link name="world"/>
  <joint name="base_joint" type="fixed">
    <parent link="world"/>
    <child link="base_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="base_link"/>
  <link name="base_link_inertia">
    <!-- mass 4.0 kg (physical_parameters.yaml); inertias left out: kinematics only -->
    <collision><origin xyz="0 0 0.045" rpy="0 0 0"/><geometry><cylinder radius="0.0762" length="0.09"/></geometry></collision>
  </link>
  <link name="shoulder_link">
    <!-- mass 3.761 kg (physical_parameters.yaml); inertias left out: kinematics only -->
    <collision><origin xyz="0 0 -0.01" rpy="0 0 0"/><geometry><cylinder radius="0.062" length="0.13"/></geometry></collision>
  </link>
  <link name="upper_arm_link">
    <!-- mass 8.058 kg (physical_parameters.yaml); inertias left out: kinematics only -->
    <collision><origin xyz="-0.2125 0 0.138" rpy="0 1.570796327 3.141592654"/><geometry><cylinder radius="0.06" length="0.425"/></geometry></collision>
  </link>
  <link name="forearm_link">
    <!-- mass 2.846 kg (physical_parameters.yaml); inertias left out: kinematics only -->
    <collision><origin xyz="-0.1961 0 0.007" rpy="0 1.570796327 3.141592654"/><geometry><cylinder radius="0.05" length="0.3922"/></geometry></collision>
  </link>
  <link name="wrist_1_link">
    <!-- mass 1.37 kg (physical_parameters.yaml); inertias left out: kinematics only -->
    <collision><origin xyz="0 -0.04985 0" rpy="0 1.570796327 -1.570796327"/><geometry><cylinder radius="0.046" length="0.0997"/></geometry></collision>
  </link>
  <link name="wrist_2_link">
    <!-- mass 1.3 kg (physical_parameters.yaml); inertias left out: kinematics only -->
    <collision><origin xyz="0 0.0498 0" rpy="0 1.570796327 1.570796327"/><geometry><cylinder radius="0.046" length="0.0996"/></geometry></collision>
  </link>
  <link name="wrist_3_link">
    <!-- mass 0.365 kg (physical_parameters.yaml); inertias left out: kinematics only -->
    <collision><origin xyz="0 0 -0.02" rpy="0 0 0"/><geometry><cylinder radius="0.04" length="0.03"/></geometry></collision>
  </link>
  <link name="ft_frame"/>
  <link name="base"/>
  <link name="flange"/>
  <link name="tool0"/>

  <joint name="base_link-base_link_inertia" type="fixed">
    <parent link="base_link"/>
    <child link="base_link_inertia"/>
    <origin xyz="0 0 0" rpy="0 0 3.141592653589793"/>
  </joint>
  <joint name="shoulder_pan_joint" type="revolute">
    <parent link="base_link_inertia"/>
    <child link="shoulder_link"/>
    <origin xyz="0 0 0.1625" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="150.0" velocity="3.141592653589793"/>
  </joint>
  <joint name="shoulder_lift_joint" type="revolute">
    <parent link="shoulder_link"/>
    <child link="upper_arm_link"/>
    <origin xyz="0 0 0" rpy="1.570796327 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="150.0" velocity="3.141592653589793"/>
  </joint>
  <joint name="elbow_joint" type="revolute">
    <parent link="upper_arm_link"/>
    <child link="forearm_link"/>
    <origin xyz="-0.425 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="150.0" velocity="3.141592653589793"/>
  </joint>
  <joint name="wrist_1_joint" type="revolute">
    <parent link="forearm_link"/>
    <child link="wrist_1_link"/>
    <origin xyz="-0.3922 0 0.1333" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="28.0" velocity="3.141592653589793"/>
  </joint>
  <joint name="wrist_2_joint" type="revolute">
    <parent link="wrist_1_link"/>
    <child link="wrist_2_link"/>
    <origin xyz="0 -0.0997 -2.044881182297852e-11" rpy="1.570796327 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="28.0" velocity="3.141592653589793"/>
  </joint>
  <joint name="wrist_3_joint" type="revolute">
    <parent link="wrist_2_link"/>
    <child link="wrist_3_link"/>
    <origin xyz="0 0.09959999999999999 -2.042830148012698e-11" rpy="1.570796326589793 3.141592653589793 3.141592653589793"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="28.0" velocity="3.141592653589793"/>
  </joint>
  <joint name="wrist_3_link-ft_frame" type="fixed">
    <parent link="wrist_3_link"/>
    <child link="ft_frame"/>
    <origin xyz="0 0 0" rpy="3.141592653589793 0 0"/>
  </joint>
  <joint name="base_link-base_fixed_joint" type="fixed">
    <parent link="base_link"/>
    <child link="base"/>
    <origin xyz="0 0 0" rpy="0 0 3.141592653589793"/>
  </joint>
  <joint name="wrist_3-flange" type="fixed">
    <parent link="wrist_3_link"/>
    <child link="flange"/>
    <origin xyz="0 0 0" rpy="0 -1.5707963267948966 -1.5707963267948966"/>
  </joint>
  <joint name="flange-tool0" type="fixed">
    <parent link="flange"/>
    <child link="tool0"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 1.5707963267948966"/>
  </joint>
</robot>
