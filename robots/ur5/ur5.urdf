<?xml version="1.0"?>
<!--
  UR5 (CB3) for cylpose, written from Universal Robots' published DH parameters:
    d1 = 0.089159, a2 = -0.425, a3 = -0.39225, d4 = 0.10915, d5 = 0.09465, d6 = 0.0823 (m),
    alpha = (pi/2, 0, 0, pi/2, -pi/2, 0), standard DH: T_i = Rz(q_i) Tz(d_i) Tx(a_i) Rx(alpha_i).
  The root link base_link is the UR controller's base frame (DH frame 0, z up) and every joint's
  zero is the controller's zero. Joint i rotates about z of the frame of link i; the constant part
  of T_i, Tz(d_i) Tx(a_i) Rx(alpha_i), is the origin of joint i+1 (xyz = a_i 0 d_i, rpy = alpha_i 0 0).
  At q = 0 the flange is at (-0.81725, -0.19145, -0.00549) m in base_link.

  Visual geometry: cylinders, named paper_link_<N>_<part> after the link numbers of Shi et al. 2019
  and painted as the paper paints them (2 blue, 3 red, 5 green, 1 and 4 grey, 6-8 black). Offsets
  along the joint-2 axis, measured from the DH plane y = 0 at q = 0 (positive towards -y of the
  base): shoulder 0.13585, elbow 0.13585 - 0.1197 = 0.01615, wrist 1 0.13585 - 0.1197 + 0.093 =
  0.10915 = d4. Radii from DESIGN.md section 2. Tube ends lie inside the housings they join, so the
  surface is closed.

  The pedestal is a fixed link under the base: a box 0.7 m high whose top is the base's mounting
  plane (z = 0), so the floor is at z = -0.7. Its visual is named "pedestal", not a paper link.
-->
<robot name="ur5">
  <material name="grey"><color rgba="0.62 0.62 0.64 1"/></material>
  <material name="blue"><color rgba="0.10 0.22 0.80 1"/></material>
  <material name="red"><color rgba="0.80 0.10 0.10 1"/></material>
  <material name="green"><color rgba="0.12 0.65 0.20 1"/></material>
  <material name="black"><color rgba="0.05 0.05 0.05 1"/></material>
  <material name="pedestal"><color rgba="0.40 0.36 0.30 1"/></material>

  <link name="base_link">
    <!-- paper link 1: fixed base, radius 0.074 -->
    <visual name="paper_link_1_base">
      <origin xyz="0 0 0.015" rpy="0 0 0"/>
      <geometry><cylinder radius="0.074" length="0.030"/></geometry>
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
      <geometry><box size="0.30 0.30 0.70"/></geometry>
      <material name="pedestal"/>
    </visual>
  </link>

  <joint name="shoulder_pan_joint" type="revolute">
    <parent link="base_link"/>
    <child link="shoulder_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="150" velocity="3.15"/>
  </joint>
  <link name="shoulder_link">
    <!-- paper link 1: shoulder-pan housing, vertical, top flush with the shoulder-lift housing -->
    <visual name="paper_link_1_pan_housing">
      <origin xyz="0 0 0.0895" rpy="0 0 0"/>
      <geometry><cylinder radius="0.074" length="0.119"/></geometry>
      <material name="grey"/>
    </visual>
    <!-- paper link 2: shoulder-lift housing on the joint-2 axis (z = d1, along -y), offset 0 to
         0.196: its inner end lies inside the pan housing, so no blue disc shows there -->
    <visual name="paper_link_2_shoulder_lift_housing">
      <origin xyz="0 -0.098 0.089159" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.060" length="0.196"/></geometry>
      <material name="blue"/>
    </visual>
    <!-- its end lid, unpainted: the paint covers the housing's curved surface, so the blue
         cluster is a cylinder wall and not a disc seen face-on (offset 0.196 to 0.200) -->
    <visual name="paper_link_1_shoulder_lift_lid">
      <origin xyz="0 -0.198 0.089159" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.0605" length="0.004"/></geometry>
      <material name="grey"/>
    </visual>
  </link>

  <joint name="shoulder_lift_joint" type="revolute">
    <parent link="shoulder_link"/>
    <child link="upper_arm_link"/>
    <origin xyz="0 0 0.089159" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="150" velocity="3.15"/>
  </joint>
  <link name="upper_arm_link">
    <!-- paper link 3: upper-arm tube along -x (shoulder to elbow) at offset 0.13585 -->
    <visual name="paper_link_3_upper_arm_tube">
      <origin xyz="-0.2125 0 0.13585" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.055" length="0.385"/></geometry>
      <material name="red"/>
    </visual>
    <!-- paper link 4: elbow housing on the joint-3 axis, offset -0.035 to 0.196 -->
    <visual name="paper_link_4_elbow_housing">
      <origin xyz="-0.425 0 0.0805" rpy="0 0 0"/>
      <geometry><cylinder radius="0.060" length="0.231"/></geometry>
      <material name="grey"/>
    </visual>
  </link>

  <joint name="elbow_joint" type="revolute">
    <parent link="upper_arm_link"/>
    <child link="forearm_link"/>
    <origin xyz="-0.425 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="150" velocity="3.15"/>
  </joint>
  <link name="forearm_link">
    <!-- paper link 5: forearm tube along -x (elbow to wrist 1) at offset 0.01615 -->
    <visual name="paper_link_5_forearm_tube">
      <origin xyz="-0.1985 0 0.01615" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.040" length="0.357"/></geometry>
      <material name="green"/>
    </visual>
  </link>

  <joint name="wrist_1_joint" type="revolute">
    <parent link="forearm_link"/>
    <child link="wrist_1_link"/>
    <origin xyz="-0.39225 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="28" velocity="3.2"/>
  </joint>
  <link name="wrist_1_link">
    <!-- paper link 6: wrist-1 housing on the joint-4 axis, offset -0.030 to d4 -->
    <visual name="paper_link_6_wrist_1_housing">
      <origin xyz="0 0 0.039575" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.13915"/></geometry>
      <material name="black"/>
    </visual>
  </link>

  <joint name="wrist_2_joint" type="revolute">
    <parent link="wrist_1_link"/>
    <child link="wrist_2_link"/>
    <origin xyz="0 0 0.10915" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="28" velocity="3.2"/>
  </joint>
  <link name="wrist_2_link">
    <!-- paper link 7: wrist-2 housing on the joint-5 axis, -0.045 to d5 -->
    <visual name="paper_link_7_wrist_2_housing">
      <origin xyz="0 0 0.024825" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.13965"/></geometry>
      <material name="black"/>
    </visual>
  </link>

  <joint name="wrist_3_joint" type="revolute">
    <parent link="wrist_2_link"/>
    <child link="wrist_3_link"/>
    <origin xyz="0 0 0.09465" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="28" velocity="3.2"/>
  </joint>
  <link name="wrist_3_link">
    <!-- paper link 8: wrist-3 housing on the joint-6 axis, -0.045 to the flange at d6 -->
    <visual name="paper_link_8_wrist_3_housing">
      <origin xyz="0 0 0.01865" rpy="0 0 0"/>
      <geometry><cylinder radius="0.039" length="0.1273"/></geometry>
      <material name="black"/>
    </visual>
  </link>

  <joint name="flange_joint" type="fixed">
    <parent link="wrist_3_link"/>
    <child link="flange"/>
    <origin xyz="0 0 0.0823" rpy="0 0 0"/>
  </joint>
  <link name="flange"/>
</robot>
