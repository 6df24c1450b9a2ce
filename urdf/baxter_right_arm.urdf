<?xml version="1.0"?>
<!--
  Baxter right arm, kinematics only (no meshes, no inertia).

  Joint origins and axes are Rethink Robotics' published kinematic parameters for Baxter
  (baxter_common/baxter_description, the same numbers as the hardware specification's link
  lengths L0..L6). Angle and speed limits are the paper's Table 1 (see FORMULATION.md section 1).
  The root link is right_arm_mount: the base frame B of every Cartesian quantity in this package.
  Positions in metres, angles in radians, speeds in rad/s.
-->
<robot name="baxter_right_arm">
  <link name="right_arm_mount"/>
  <link name="right_upper_shoulder"/>
  <link name="right_lower_shoulder"/>
  <link name="right_upper_elbow"/>
  <link name="right_lower_elbow"/>
  <link name="right_upper_forearm"/>
  <link name="right_lower_forearm"/>
  <link name="right_wrist"/>
  <link name="right_hand"/>

  <joint name="right_s0" type="revolute">
    <origin rpy="0 0 0" xyz="0.055695 0 0.011038"/>
    <axis xyz="0 0 1"/>
    <parent link="right_arm_mount"/>
    <child link="right_upper_shoulder"/>
    <limit effort="50.0" lower="-1.70" upper="1.70" velocity="2.0"/>
  </joint>
  <joint name="right_s1" type="revolute">
    <origin rpy="-1.57079632679 0 0" xyz="0.069 0 0.27035"/>
    <axis xyz="0 0 1"/>
    <parent link="right_upper_shoulder"/>
    <child link="right_lower_shoulder"/>
    <limit effort="50.0" lower="-2.14" upper="1.04" velocity="2.0"/>
  </joint>
  <joint name="right_e0" type="revolute">
    <origin rpy="1.57079632679 0 1.57079632679" xyz="0.102 0 0"/>
    <axis xyz="0 0 1"/>
    <parent link="right_lower_shoulder"/>
    <child link="right_upper_elbow"/>
    <limit effort="50.0" lower="-3.02" upper="3.02" velocity="2.0"/>
  </joint>
  <joint name="right_e1" type="revolute">
    <origin rpy="-1.57079632679 -1.57079632679 0" xyz="0.069 0 0.26242"/>
    <axis xyz="0 0 1"/>
    <parent link="right_upper_elbow"/>
    <child link="right_lower_elbow"/>
    <limit effort="50.0" lower="-0.05" upper="2.61" velocity="4.0"/>
  </joint>
  <joint name="right_w0" type="revolute">
    <origin rpy="1.57079632679 0 1.57079632679" xyz="0.10359 0 0"/>
    <axis xyz="0 0 1"/>
    <parent link="right_lower_elbow"/>
    <child link="right_upper_forearm"/>
    <limit effort="15.0" lower="-3.05" upper="3.05" velocity="4.0"/>
  </joint>
  <joint name="right_w1" type="revolute">
    <origin rpy="-1.57079632679 -1.57079632679 0" xyz="0.01 0 0.2707"/>
    <axis xyz="0 0 1"/>
    <parent link="right_upper_forearm"/>
    <child link="right_lower_forearm"/>
    <limit effort="15.0" lower="-1.57" upper="2.09" velocity="4.0"/>
  </joint>
  <joint name="right_w2" type="revolute">
    <origin rpy="1.57079632679 0 1.57079632679" xyz="0.115975 0 0"/>
    <axis xyz="0 0 1"/>
    <parent link="right_lower_forearm"/>
    <child link="right_wrist"/>
    <limit effort="15.0" lower="-3.05" upper="3.05" velocity="4.0"/>
  </joint>
  <joint name="right_hand_joint" type="fixed">
    <origin rpy="0 0 0" xyz="0 0 0.11355"/>
    <parent link="right_wrist"/>
    <child link="right_hand"/>
  </joint>
</robot>
