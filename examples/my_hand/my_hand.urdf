<?xml version="1.0"?>
<robot name="my_hand">
  <link name="palm">
    <inertial><mass value="0.3"/><inertia ixx="1e-4" iyy="1e-4" izz="1e-4" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.04"/><geometry><box size="0.02 0.09 0.08"/></geometry></visual>
    <collision><origin xyz="0 0 0.04"/><geometry><box size="0.02 0.09 0.08"/></geometry></collision>
  </link>
  <link name="index_proximal">
    <inertial><mass value="0.02"/><inertia ixx="1e-6" iyy="1e-6" izz="1e-6" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.025"/><geometry><cylinder radius="0.008" length="0.05"/></geometry></visual>
    <collision><origin xyz="0 0 0.025"/><geometry><cylinder radius="0.008" length="0.05"/></geometry></collision>
  </link>
  <link name="index_distal">
    <inertial><mass value="0.02"/><inertia ixx="1e-6" iyy="1e-6" izz="1e-6" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.0175"/><geometry><cylinder radius="0.008" length="0.035"/></geometry></visual>
    <collision><origin xyz="0 0 0.0175"/><geometry><cylinder radius="0.008" length="0.035"/></geometry></collision>
  </link>
  <link name="index_tip">
    <inertial><mass value="0.02"/><inertia ixx="1e-6" iyy="1e-6" izz="1e-6" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="index_flex" type="revolute">
    <parent link="palm"/><child link="index_proximal"/>
    <origin xyz="0.005 0.025 0.08" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.2" upper="1.6" effort="0.7" velocity="6"/>
  </joint>
  <joint name="index_distal_joint" type="revolute">
    <parent link="index_proximal"/><child link="index_distal"/>
    <origin xyz="0 0 0.05" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.0" upper="1.5" effort="0.7" velocity="6"/>
    <mimic joint="index_flex" multiplier="0.9" offset="0.1"/>
  </joint>
  <joint name="index_tip_joint" type="fixed">
    <parent link="index_distal"/><child link="index_tip"/>
    <origin xyz="0 0 0.035" rpy="0 0 0"/>
  </joint>
  <link name="middle_proximal">
    <inertial><mass value="0.02"/><inertia ixx="1e-6" iyy="1e-6" izz="1e-6" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.025"/><geometry><cylinder radius="0.008" length="0.05"/></geometry></visual>
    <collision><origin xyz="0 0 0.025"/><geometry><cylinder radius="0.008" length="0.05"/></geometry></collision>
  </link>
  <link name="middle_distal">
    <inertial><mass value="0.02"/><inertia ixx="1e-6" iyy="1e-6" izz="1e-6" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.0175"/><geometry><cylinder radius="0.008" length="0.035"/></geometry></visual>
    <collision><origin xyz="0 0 0.0175"/><geometry><cylinder radius="0.008" length="0.035"/></geometry></collision>
  </link>
  <link name="middle_tip">
    <inertial><mass value="0.02"/><inertia ixx="1e-6" iyy="1e-6" izz="1e-6" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="middle_flex" type="revolute">
    <parent link="palm"/><child link="middle_proximal"/>
    <origin xyz="0.005 0.0 0.08" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.2" upper="1.6" effort="0.7" velocity="6"/>
  </joint>
  <joint name="middle_distal_joint" type="revolute">
    <parent link="middle_proximal"/><child link="middle_distal"/>
    <origin xyz="0 0 0.05" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.0" upper="1.5" effort="0.7" velocity="6"/>
    <mimic joint="middle_flex" multiplier="1.1" offset="0.0"/>
  </joint>
  <joint name="middle_tip_joint" type="fixed">
    <parent link="middle_distal"/><child link="middle_tip"/>
    <origin xyz="0 0 0.035" rpy="0 0 0"/>
  </joint>
  <link name="thumb_base">
    <inertial><mass value="0.02"/><inertia ixx="1e-6" iyy="1e-6" izz="1e-6" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.01"/><geometry><cylinder radius="0.008" length="0.02"/></geometry></visual>
    <collision><origin xyz="0 0 0.01"/><geometry><cylinder radius="0.008" length="0.02"/></geometry></collision>
  </link>
  <link name="thumb_proximal">
    <inertial><mass value="0.02"/><inertia ixx="1e-6" iyy="1e-6" izz="1e-6" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.02"/><geometry><cylinder radius="0.008" length="0.04"/></geometry></visual>
    <collision><origin xyz="0 0 0.02"/><geometry><cylinder radius="0.008" length="0.04"/></geometry></collision>
  </link>
  <link name="thumb_distal">
    <inertial><mass value="0.02"/><inertia ixx="1e-6" iyy="1e-6" izz="1e-6" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.015"/><geometry><cylinder radius="0.008" length="0.03"/></geometry></visual>
    <collision><origin xyz="0 0 0.015"/><geometry><cylinder radius="0.008" length="0.03"/></geometry></collision>
  </link>
  <link name="thumb_tip">
    <inertial><mass value="0.02"/><inertia ixx="1e-6" iyy="1e-6" izz="1e-6" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="thumb_rotate" type="revolute">
    <parent link="palm"/><child link="thumb_base"/>
    <origin xyz="0.015 0.045 0.02" rpy="0.6 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.3" upper="1.2" effort="0.7" velocity="6"/>
  </joint>
  <joint name="thumb_flex" type="revolute">
    <parent link="thumb_base"/><child link="thumb_proximal"/>
    <origin xyz="0 0 0.02" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.2" upper="1.2" effort="0.7" velocity="6"/>
  </joint>
  <joint name="thumb_distal_joint" type="revolute">
    <parent link="thumb_proximal"/><child link="thumb_distal"/>
    <origin xyz="0 0 0.04" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0.0" upper="1.0" effort="0.7" velocity="6"/>
    <mimic joint="thumb_flex" multiplier="0.8" offset="0.0"/>
  </joint>
  <joint name="thumb_tip_joint" type="fixed">
    <parent link="thumb_distal"/><child link="thumb_tip"/>
    <origin xyz="0 0 0.03" rpy="0 0 0"/>
  </joint>
  <link name="camera">
    <inertial><mass value="0.02"/><inertia ixx="1e-6" iyy="1e-6" izz="1e-6" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.005"/><geometry><cylinder radius="0.008" length="0.01"/></geometry></visual>
    <collision><origin xyz="0 0 0.005"/><geometry><cylinder radius="0.008" length="0.01"/></geometry></collision>
  </link>
  <joint name="camera_tilt" type="revolute">
    <parent link="palm"/><child link="camera"/>
    <origin xyz="-0.02 0 0.02" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.5" upper="0.5" effort="0.7" velocity="6"/>
  </joint>
</robot>
