<?xml version="1.0"?>
<!-- DENSO VS060 6-DoF arm carrying the cylindrical grasp target, for psvf.
     Kinematics (joint origins, axes, position and velocity limits): DENSO's published description,
     DENSORobot/denso_robot_ros, denso_robot_descriptions/vs060_description/vs060.urdf.
     That description carries placeholder inertias (1 kg, 1 kg m^2) and efforts (1); the masses,
     inertias (solid cylinders along each link), torque limits, damping, friction and armature
     (reflected rotor inertia, psvf extension attribute of <dynamics>) here are psvf estimates
     (total arm mass about 24 kg plus the target).
     Target: a cylinder (radius 0.03 m, length 0.20 m, 0.4 kg) held on the flange by a 0.05 m stem,
     its axis along the flange z axis; frame `target` is at the cylinder's centre, z along its axis.
     Visual geometry (for the view; no effect on kinematics or dynamics): cylinders along each link between
     its joint origins, radii psvf estimates (0.08 m at the base down to 0.035 m at the flange). -->
<robot name="vs060">
  <link name="base_link">
    <visual>
      <origin xyz="0 0 0.09075" rpy="0 0 0"/>
      <geometry><cylinder radius="0.08" length="0.1815"/></geometry>
    </visual>
  </link>
  <joint name="joint_1" type="revolute">
    <parent link="base_link"/>
    <child link="J1"/>
    <origin xyz="0 0 0.1815" rpy="0 0 0"/>
    <axis xyz="0 0 1.0"/>
    <limit lower="-2.96706" upper="2.96706" effort="70.0" velocity="3.92699081698724"/>
    <dynamics damping="2.0" friction="1.0" armature="0.2"/>
  </joint>
  <link name="J1">
    <inertial>
      <origin xyz="0 0 0.08" rpy="0 0 0"/>
      <mass value="9.0"/>
      <inertia ixx="0.0336" ixy="0" ixz="0" iyy="0.0336" iyz="0" izz="0.0288"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.08175" rpy="0 0 0"/>
      <geometry><cylinder radius="0.07" length="0.1635"/></geometry>
    </visual>
    <visual>
      <origin xyz="0 0 0.1635" rpy="0 0 0"/>
      <geometry><sphere radius="0.07"/></geometry>
    </visual>
  </link>
  <joint name="joint_2" type="revolute">
    <parent link="J1"/>
    <child link="J2"/>
    <origin xyz="0 0 0.1635" rpy="0 0 0"/>
    <axis xyz="0 1.0 0"/>
    <limit lower="-2.094395" upper="2.094395" effort="70.0" velocity="2.61799387799149"/>
    <dynamics damping="2.0" friction="1.0" armature="0.2"/>
  </joint>
  <link name="J2">
    <inertial>
      <origin xyz="0 0 0.15" rpy="0 0 0"/>
      <mass value="7.0"/>
      <inertia ixx="0.0605646" ixy="0" ixz="0" iyy="0.0605646" iyz="0" izz="0.0126"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.1525" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.305"/></geometry>
    </visual>
    <visual>
      <origin xyz="0 0 0.305" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </visual>
  </link>
  <joint name="joint_3" type="revolute">
    <parent link="J2"/>
    <child link="J3"/>
    <origin xyz="0 0 0.305" rpy="0 0 0"/>
    <axis xyz="0 1.0 0"/>
    <limit lower="-2.181662" upper="2.70526" effort="40.0" velocity="2.85832571599111"/>
    <dynamics damping="1.0" friction="0.5" armature="0.06"/>
  </joint>
  <link name="J3">
    <inertial>
      <origin xyz="0 0 0.08" rpy="0 0 0"/>
      <mass value="4.0"/>
      <inertia ixx="0.0110333" ixy="0" ixz="0" iyy="0.0110333" iyz="0" izz="0.005"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.08225" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.1645"/></geometry>
    </visual>
  </link>
  <joint name="joint_4" type="revolute">
    <parent link="J3"/>
    <child link="J4"/>
    <origin xyz="-0.01 0 0.1645" rpy="0 0 0"/>
    <axis xyz="0 0 1.0"/>
    <limit lower="-4.712389" upper="4.712389" effort="15.0" velocity="3.92699081698724"/>
    <dynamics damping="0.3" friction="0.2" armature="0.01"/>
  </joint>
  <link name="J4">
    <inertial>
      <origin xyz="0 0 0.07" rpy="0 0 0"/>
      <mass value="2.5"/>
      <inertia ixx="0.00534896" ixy="0" ixz="0" iyy="0.00534896" iyz="0" izz="0.00253125"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.06775" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.1355"/></geometry>
    </visual>
    <visual>
      <origin xyz="0 0 0.1355" rpy="0 0 0"/>
      <geometry><sphere radius="0.045"/></geometry>
    </visual>
  </link>
  <joint name="joint_5" type="revolute">
    <parent link="J4"/>
    <child link="J5"/>
    <origin xyz="0 0 0.1355" rpy="0 0 0"/>
    <axis xyz="0 1.0 0"/>
    <limit lower="-2.094395" upper="2.094395" effort="15.0" velocity="3.02168853397778"/>
    <dynamics damping="0.3" friction="0.2" armature="0.01"/>
  </joint>
  <link name="J5">
    <inertial>
      <origin xyz="0 0 0.035" rpy="0 0 0"/>
      <mass value="1.2"/>
      <inertia ixx="0.00097" ixy="0" ixz="0" iyy="0.00097" iyz="0" izz="0.00096"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.035" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.07"/></geometry>
    </visual>
  </link>
  <joint name="joint_6" type="revolute">
    <parent link="J5"/>
    <child link="J6"/>
    <origin xyz="0 0 0.07" rpy="0 0 0"/>
    <axis xyz="0 0 1.0"/>
    <limit lower="-6.283185" upper="6.283185" effort="8.0" velocity="6.28318530717959"/>
    <dynamics damping="0.1" friction="0.1" armature="0.005"/>
  </joint>
  <link name="J6">
    <inertial>
      <origin xyz="0 0 0.01" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="7.75e-05" ixy="0" ixz="0" iyy="7.75e-05" iyz="0" izz="0.000135"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.02"/></geometry>
    </visual>
  </link>
  <joint name="flange_joint" type="fixed">
    <parent link="J6"/>
    <child link="flange"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="flange">
    <visual>
      <origin xyz="0 0 0.025" rpy="0 0 0"/>
      <geometry><cylinder radius="0.01" length="0.05"/></geometry>
    </visual>
  </link>
  <joint name="target_joint" type="fixed">
    <parent link="flange"/>
    <child link="target"/>
    <origin xyz="0 0 0.15" rpy="0 0 0"/>
  </joint>
  <link name="target">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.00142333" ixy="0" ixz="0" iyy="0.00142333" iyz="0" izz="0.00018"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.03" length="0.2"/></geometry>
    </visual>
  </link>
</robot>
