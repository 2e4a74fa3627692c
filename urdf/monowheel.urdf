<?xml version="1.0"?>
<!-- Generated from monowheel_sim/model/params.py (the default vehicle) by
     python -m monowheel_sim.tools.generate; do not edit by hand.
     Joints, frames and signs: monowheel_sim/config/description.py,
     docs/ros_interfaces.md. -->
<robot name="monowheel">
  <material name="tyre"><color rgba="0.15 0.15 0.15 1"/></material>
  <material name="spoke"><color rgba="0.8 0.8 0.8 1"/></material>
  <material name="body"><color rgba="0.85 0.35 0.1 1"/></material>

  <!-- The wheel centre O; x forward, z up; does not rotate. -->
  <link name="base_link"/>

  <link name="wheel">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="35"/>
      <inertia ixx="8.85" ixy="0" ixz="0" iyy="17.7" iyz="0" izz="8.85"/>
    </inertial>
    <visual name="tyre">
      <origin xyz="0 0 0" rpy="1.57079632679 0 0"/>
      <geometry><cylinder radius="0.75" length="0.2"/></geometry>
      <material name="tyre"/>
    </visual>
    <visual name="spoke_x">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="1.425 0.06 0.04"/></geometry>
      <material name="spoke"/>
    </visual>
    <visual name="spoke_z">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.04 0.06 1.425"/></geometry>
      <material name="spoke"/>
    </visual>
  </link>
  <joint name="wheel_joint" type="continuous">
    <parent link="base_link"/>
    <child link="wheel"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
  </joint>

  <link name="frame">
    <inertial>
      <origin xyz="0 0 -0.3" rpy="0 0 0"/>
      <mass value="130"/>
      <inertia ixx="12" ixy="0" ixz="0" iyy="12" iyz="0" izz="12"/>
    </inertial>
    <visual name="arm">
      <origin xyz="0 0 -0.15" rpy="0 1.57079632679 0"/>
      <geometry><box size="0.3 0.05 0.05"/></geometry>
      <material name="body"/>
    </visual>
    <visual name="body">
      <origin xyz="0 0 -0.3" rpy="0 0 0"/>
      <geometry><box size="0.3 0.1 0.3"/></geometry>
      <material name="body"/>
    </visual>
  </link>
  <joint name="frame_joint" type="continuous">
    <parent link="base_link"/>
    <child link="frame"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
  </joint>

  <!-- The drive: the wheel relative to the frame (theta2 - theta1), actuated. The
       wheel's mass is on wheel (above); this reference link has none. -->
  <link name="drive"/>
  <joint name="drive_joint" type="continuous">
    <parent link="frame"/>
    <child link="drive"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit effort="736.842105263" velocity="13.4639685154"/>
  </joint>

  <!-- The interfaces as ros2_control names them. The mock hardware loads them in
       ros2_control_node; it does not simulate: sim_node does, through its topics
       (docs/ros_interfaces.md). Efforts [N m], about +y. -->
  <ros2_control name="monowheel" type="system">
    <hardware>
      <plugin>mock_components/GenericSystem</plugin>
    </hardware>
    <joint name="drive_joint">
      <command_interface name="effort">
        <param name="min">-736.842105263</param>
        <param name="max">736.842105263</param>
      </command_interface>
      <state_interface name="position"/>
      <state_interface name="velocity"/>
      <state_interface name="effort"/>
    </joint>
    <joint name="frame_joint">
      <state_interface name="position"/>
      <state_interface name="velocity"/>
      <state_interface name="effort"/>
    </joint>
    <joint name="wheel_joint">
      <state_interface name="position"/>
      <state_interface name="velocity"/>
      <state_interface name="effort"/>
    </joint>
    <gpio name="brake">
      <command_interface name="couple">
        <param name="min">0</param>
        <param name="max">600</param>
      </command_interface>
      <state_interface name="couple"/>
    </gpio>
  </ros2_control>
</robot>
