# The planar 5R arm defined by its URDF (config/planar_5r.urdf, copied here verbatim as the
# robot_description string parameter, as robot_state_publisher takes it), among the paper's 5R
# polygons. The URDF gives joint_names, link_lengths, joint limits and velocity limits; the node
# takes the chain from base_frame to tip_frame.
# ros2 run fibration_ros fibration_node --ros-args --params-file config/planar_5r_urdf.yaml
/**:
  ros__parameters:
    base_frame: base_link
    tip_frame: tool0
    obstacles_file: package://fibration_ros/config/paper_5r_scenario.yaml
    goal: [-2.2, -1.6]
    goal_tolerance: 0.02
    max_joint_velocity: 1.0          # the smaller of this and the URDF's limit, per joint
    max_joint_acceleration: 2.0
    planning_timeout: 5.0
    robot_description: |
      <?xml version="1.0"?>
      <!-- The paper's planar 5R arm (l = 1.0, 1.0, 0.8, 0.6, 0.4 m) with joint limits, for
           fibration_ros (config/planar_5r_urdf.yaml) and robot_state_publisher. Every joint turns
           about +z, every origin lies in the xy plane of base_link; tool0 (a fixed joint) is the tip. -->
      <robot name="planar_5r">
        <link name="base_link">
          <visual><geometry><cylinder radius="0.08" length="0.05"/></geometry></visual>
        </link>
        <joint name="joint1" type="revolute">
          <parent link="base_link"/>
          <child link="link1"/>
          <origin xyz="0 0 0" rpy="0 0 0"/>
          <axis xyz="0 0 1"/>
          <limit lower="-2.9" upper="2.9" velocity="1.0" effort="50"/>
        </joint>
        <link name="link1">
          <visual>
            <origin xyz="0.5 0 0" rpy="0 0 0"/>
            <geometry><box size="1 0.04 0.02"/></geometry>
            <material name="link1_colour"><color rgba="0.2 0.4 0.8 1"/></material>
          </visual>
        </link>
        <joint name="joint2" type="revolute">
          <parent link="link1"/>
          <child link="link2"/>
          <origin xyz="1 0 0" rpy="0 0 0"/>
          <axis xyz="0 0 1"/>
          <limit lower="-2.6" upper="2.6" velocity="1.2" effort="50"/>
        </joint>
        <link name="link2">
          <visual>
            <origin xyz="0.5 0 0" rpy="0 0 0"/>
            <geometry><box size="1 0.04 0.02"/></geometry>
            <material name="link2_colour"><color rgba="0.3 0.6 0.9 1"/></material>
          </visual>
        </link>
        <joint name="joint3" type="revolute">
          <parent link="link2"/>
          <child link="link3"/>
          <origin xyz="1 0 0" rpy="0 0 0"/>
          <axis xyz="0 0 1"/>
          <limit lower="-2.6" upper="2.6" velocity="1.5" effort="50"/>
        </joint>
        <link name="link3">
          <visual>
            <origin xyz="0.4 0 0" rpy="0 0 0"/>
            <geometry><box size="0.8 0.04 0.02"/></geometry>
            <material name="link3_colour"><color rgba="0.2 0.7 0.5 1"/></material>
          </visual>
        </link>
        <joint name="joint4" type="revolute">
          <parent link="link3"/>
          <child link="link4"/>
          <origin xyz="0.8 0 0" rpy="0 0 0"/>
          <axis xyz="0 0 1"/>
          <limit lower="-2.6" upper="2.6" velocity="2.0" effort="50"/>
        </joint>
        <link name="link4">
          <visual>
            <origin xyz="0.3 0 0" rpy="0 0 0"/>
            <geometry><box size="0.6 0.04 0.02"/></geometry>
            <material name="link4_colour"><color rgba="0.8 0.6 0.2 1"/></material>
          </visual>
        </link>
        <joint name="joint5" type="revolute">
          <parent link="link4"/>
          <child link="link5"/>
          <origin xyz="0.6 0 0" rpy="0 0 0"/>
          <axis xyz="0 0 1"/>
          <limit lower="-2.6" upper="2.6" velocity="2.5" effort="50"/>
        </joint>
        <link name="link5">
          <visual>
            <origin xyz="0.2 0 0" rpy="0 0 0"/>
            <geometry><box size="0.4 0.04 0.02"/></geometry>
            <material name="link5_colour"><color rgba="0.8 0.3 0.3 1"/></material>
          </visual>
        </link>
        <joint name="tool0_joint" type="fixed">
          <parent link="link5"/>
          <child link="tool0"/>
          <origin xyz="0.4 0 0" rpy="0 0 0"/>
        </joint>
        <link name="tool0"/>
      </robot>
