<?xml version="1.0"?>
<!--
  The RTR arm of Dyba & Mazur, Section 5 (Figure 4).
  q1: rotation about the vertical z axis; q2: translation along z; q3: rotation about the horizontal
  axis normal to the arm, at the end of a horizontal arm of length l2 = 1.5 m; link 3 of l3 = 1 m.
  Each link weighs 20 kg, as a point mass at its distal end (zero rotational inertia about its centre
  of mass); link 1's mass lies on the z axis. Forward kinematics of the frame "tip":
    k(q) = ((l2 + l3 cos q3) cos q1, (l2 + l3 cos q3) sin q1, q2 + l3 sin q3).
  Collision geometry: the visual shapes.
-->
<robot name="rtr">
  <!-- Read by MuJoCo when it loads this file (Pinocchio passes it over): the point masses have no
       rotational inertia, which MuJoCo refuses for a moving body, so its inertias are bounded
       below by 1e-9 kg·m² (what pathctl's own MuJoCo plant does); visuals carry no mass. -->
  <mujoco>
    <compiler boundinertia="1e-9" discardvisual="true"/>
  </mujoco>
  <material name="base_grey"><color rgba="0.55 0.57 0.60 1"/></material>
  <material name="link_blue"><color rgba="0.20 0.45 0.80 1"/></material>
  <material name="link_orange"><color rgba="0.95 0.55 0.15 1"/></material>
  <material name="tip_red"><color rgba="0.85 0.10 0.10 1"/></material>

  <link name="base_link">
    <visual>
      <origin xyz="0 0 -2.05" rpy="0 0 0"/>
      <geometry><cylinder radius="0.25" length="0.1"/></geometry>
      <material name="base_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 -2.05" rpy="0 0 0"/>
      <geometry><cylinder radius="0.25" length="0.1"/></geometry>
    </collision>
  </link>

  <!-- Link 1: the vertical column, turned by q1. Its 20 kg lie on the z axis. -->
  <joint name="q1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.28318531" upper="6.28318531" effort="2000" velocity="3.0"/>
  </joint>
  <link name="link1">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="20"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="4.0"/></geometry>
      <material name="base_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="4.0"/></geometry>
    </collision>
  </link>

  <!-- Link 2: the horizontal arm of l2 = 1.5 m, raised by q2; 20 kg at its distal end. -->
  <joint name="q2" type="prismatic">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.0" upper="2.0" effort="3000" velocity="1.5"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="1.5 0 0" rpy="0 0 0"/>
      <mass value="20"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.2 0.2 0.16"/></geometry>
      <material name="link_blue"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.2 0.2 0.16"/></geometry>
    </collision>
    <visual>
      <origin xyz="0.75 0 0" rpy="0 0 0"/>
      <geometry><box size="1.5 0.08 0.08"/></geometry>
      <material name="link_blue"/>
    </visual>
    <collision>
      <origin xyz="0.75 0 0" rpy="0 0 0"/>
      <geometry><box size="1.5 0.08 0.08"/></geometry>
    </collision>
  </link>

  <!-- Link 3: l3 = 1 m, turned by q3 about the horizontal axis normal to the arm; 20 kg at its end.
       The axis is -y so that a positive q3 raises the tip: z = q2 + l3 sin q3. -->
  <joint name="q3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="1.5 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-3.14159265" upper="3.14159265" effort="1500" velocity="3.0"/>
  </joint>
  <link name="link3">
    <inertial>
      <origin xyz="1.0 0 0" rpy="0 0 0"/>
      <mass value="20"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.57079633 0 0"/>
      <geometry><cylinder radius="0.07" length="0.14"/></geometry>
      <material name="link_orange"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="1.57079633 0 0"/>
      <geometry><cylinder radius="0.07" length="0.14"/></geometry>
    </collision>
    <visual>
      <origin xyz="0.5 0 0" rpy="0 1.57079633 0"/>
      <geometry><cylinder radius="0.035" length="1.0"/></geometry>
      <material name="link_orange"/>
    </visual>
    <collision>
      <origin xyz="0.5 0 0" rpy="0 1.57079633 0"/>
      <geometry><cylinder radius="0.035" length="1.0"/></geometry>
    </collision>
    <visual>
      <origin xyz="1.0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.05"/></geometry>
      <material name="tip_red"/>
    </visual>
    <collision>
      <origin xyz="1.0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.05"/></geometry>
    </collision>
  </link>

  <!-- The guidance point: the distal end of link 3. -->
  <joint name="tip_joint" type="fixed">
    <parent link="link3"/>
    <child link="tip"/>
    <origin xyz="1.0 0 0" rpy="0 0 0"/>
  </joint>
  <!-- The tip carries no geometry of its own (its sphere is link 3's, at the same place): a link
       with geometry but no inertial would get one derived from the geometry in MuJoCo. -->
  <link name="tip"/>
</robot>
