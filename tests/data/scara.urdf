<?xml version="1.0"?>
<!-- A SCARA written by hand: two yaw joints (0.35 m and 0.3 m arms), a vertical quill, a roll
     at its foot; the tool point sits 0.05 m off the roll's axis, so the four joints are one
     more than the position task. Revolute joints limited to 1 rad/s. Used by the tests. -->
<robot name="scara">
  <link name="base">
    <collision><origin xyz="0 0 0.2"/><geometry><cylinder radius="0.08" length="0.4"/></geometry></collision>
    <inertial><mass value="8.0"/><origin xyz="0 0 0.2"/>
      <inertia ixx="0.1" iyy="0.1" izz="0.03" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <link name="arm1">
    <collision><origin xyz="0.175 0 0.03"/><geometry><box size="0.35 0.08 0.06"/></geometry></collision>
    <inertial><mass value="3.0"/><origin xyz="0.175 0 0.03"/>
      <inertia ixx="0.003" iyy="0.032" izz="0.032" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <link name="arm2">
    <collision><origin xyz="0.15 0 0.03"/><geometry><box size="0.3 0.07 0.06"/></geometry></collision>
    <inertial><mass value="2.0"/><origin xyz="0.15 0 0.03"/>
      <inertia ixx="0.002" iyy="0.016" izz="0.016" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <link name="quill">
    <collision><origin xyz="0 0 -0.1"/><geometry><cylinder radius="0.015" length="0.3"/></geometry></collision>
    <inertial><mass value="0.8"/><origin xyz="0 0 -0.1"/>
      <inertia ixx="0.006" iyy="0.006" izz="0.0001" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <link name="flange">
    <inertial><mass value="0.4"/><origin xyz="0.025 0 -0.02"/>
      <inertia ixx="0.0003" iyy="0.0003" izz="0.0003" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <link name="tool"/>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="arm1"/><origin xyz="0 0 0.4"/><axis xyz="0 0 1"/>
    <limit lower="-2.5" upper="2.5" effort="60" velocity="1.0"/>
  </joint>
  <joint name="j2" type="revolute">
    <parent link="arm1"/><child link="arm2"/><origin xyz="0.35 0 0.06"/><axis xyz="0 0 1"/>
    <limit lower="-2.5" upper="2.5" effort="30" velocity="1.0"/>
  </joint>
  <joint name="j3" type="prismatic">
    <parent link="arm2"/><child link="quill"/><origin xyz="0.3 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-0.2" upper="0.0" effort="100" velocity="0.5"/>
  </joint>
  <joint name="j4" type="revolute">
    <parent link="quill"/><child link="flange"/><origin xyz="0 0 -0.25"/><axis xyz="0 0 1"/>
    <limit lower="-3.0" upper="3.0" effort="5" velocity="1.0"/>
  </joint>
  <joint name="tool_joint" type="fixed">
    <parent link="flange"/><child link="tool"/><origin xyz="0.05 0 -0.03"/>
  </joint>
</robot>
