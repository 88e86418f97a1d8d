<?xml version="1.0"?>
<!-- Written by robots/generate_ur.py: do not edit, rerun it.
  UR10 (CB3), DH d1 0.1273, a2 -0.612, a3 -0.5723, d4 0.163941, d5 0.1157, d6 0.0922;
  offsets along the joint-2 axis: shoulder 0.220941, elbow -0.1719.
  Frames and zeroes as robots/ur5/ur5.urdf. Meshes: closed lathes, one per part. -->
<robot name="ur10">
  <material name="grey"><color rgba="0.62 0.62 0.64 1"/></material>
  <material name="black"><color rgba="0.05 0.05 0.05 1"/></material>
  <material name="pedestal"><color rgba="0.40 0.36 0.30 1"/></material>

  <link name="base_link">
    <visual name="paper_link_1_base">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/base.obj"/></geometry>
      <material name="grey"/>
    </visual>
  </link>
  <joint name="pedestal_joint" type="fixed">
    <parent link="base_link"/>
    <child link="pedestal"/>
    <origin xyz="0 0 -0.35" rpy="0 0 0"/>
  </joint>
  <link name="pedestal">
    <visual name="pedestal">
      <geometry><box size="0.30 0.30 0.7"/></geometry>
      <material name="pedestal"/>
    </visual>
  </link>

  <joint name="shoulder_pan_joint" type="revolute">
    <parent link="base_link"/>
    <child link="shoulder_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="330" velocity="3.15"/>
  </joint>
  <link name="shoulder_link">
    <visual name="paper_link_1_pan_housing">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/pan_housing.obj"/></geometry>
      <material name="grey"/>
    </visual>
    <visual name="paper_link_1_shoulder_lift_housing">
      <origin xyz="0 0 0.1273" rpy="1.5707963267948966 0 0"/>
      <geometry><mesh filename="meshes/shoulder_housing.obj"/></geometry>
      <material name="grey"/>
    </visual>
  </link>
  <joint name="shoulder_lift_joint" type="revolute">
    <parent link="shoulder_link"/>
    <child link="upper_arm_link"/>
    <origin xyz="0 0 0.1273" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="330" velocity="3.15"/>
  </joint>
  <link name="upper_arm_link">
    <visual name="paper_link_3_upper_arm_tube">
      <origin xyz="0 0 0.220941" rpy="0 -1.5707963267948966 0"/>
      <geometry><mesh filename="meshes/upper_arm_tube.obj"/></geometry>
      <material name="grey"/>
    </visual>
    <visual name="paper_link_4_elbow_housing">
      <origin xyz="-0.612 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/elbow_housing.obj"/></geometry>
      <material name="grey"/>
    </visual>
  </link>
  <joint name="elbow_joint" type="revolute">
    <parent link="upper_arm_link"/>
    <child link="forearm_link"/>
    <origin xyz="-0.612 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="150" velocity="3.15"/>
  </joint>
  <link name="forearm_link">
    <visual name="paper_link_5_forearm_tube">
      <origin xyz="0 0 0.049041" rpy="0 -1.5707963267948966 0"/>
      <geometry><mesh filename="meshes/forearm_tube.obj"/></geometry>
      <material name="grey"/>
    </visual>
  </link>
  <joint name="wrist_1_joint" type="revolute">
    <parent link="forearm_link"/>
    <child link="wrist_1_link"/>
    <origin xyz="-0.5723 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="54" velocity="3.15"/>
  </joint>
  <link name="wrist_1_link">
    <visual name="paper_link_6_wrist_1_housing">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/wrist_1_housing.obj"/></geometry>
      <material name="black"/>
    </visual>
  </link>
  <joint name="wrist_2_joint" type="revolute">
    <parent link="wrist_1_link"/>
    <child link="wrist_2_link"/>
    <origin xyz="0 0 0.163941" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="54" velocity="3.15"/>
  </joint>
  <link name="wrist_2_link">
    <visual name="paper_link_7_wrist_2_housing">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/wrist_2_housing.obj"/></geometry>
      <material name="black"/>
    </visual>
  </link>
  <joint name="wrist_3_joint" type="revolute">
    <parent link="wrist_2_link"/>
    <child link="wrist_3_link"/>
    <origin xyz="0 0 0.1157" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="54" velocity="3.15"/>
  </joint>
  <link name="wrist_3_link">
    <visual name="paper_link_8_wrist_3_housing">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/wrist_3_housing.obj"/></geometry>
      <material name="black"/>
    </visual>
    <visual name="paper_link_8_flange">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/flange.obj"/></geometry>
      <material name="grey"/>
    </visual>
  </link>
  <joint name="flange_joint" type="fixed">
    <parent link="wrist_3_link"/>
    <child link="flange"/>
    <origin xyz="0 0 0.0922" rpy="0 0 0"/>
  </joint>
  <link name="flange"/>
</robot>
