"""What the ROS tests and the node benchmarks drive the node with: a colcon install and the node
process as `ros2 run` starts it (node_process), the test's own rclpy node (dds), and one node's
topics and services (planner_io)."""
