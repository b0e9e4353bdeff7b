<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>fibration_ros</name>
  <version>0.1.0</version>
  <description>
    Motion planner for planar n-R arms that either returns a verified joint trajectory or proves
    that none exists (stage by stage over the arm's fibration), as a ROS 2 node.
  </description>
  <maintainer email="maintainers@fibration-ros.dev">fibration_ros maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-shapely</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-numba</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <!-- reads the images of map_server maps -->
  <exec_depend>python3-pil</exec_depend>
  <!-- urdf_parser_py (PyPI: urdfdom-py), reads the robot's URDF -->
  <exec_depend>urdfdom_py</exec_depend>
  <!-- only the fibration-demo script draws its picture -->
  <exec_depend>python3-matplotlib</exec_depend>

  <test_depend>domain_coordinator</test_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
