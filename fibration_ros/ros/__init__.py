"""The ROS 2 layer: the node and everything that speaks rclpy or messages. Imports the planner and
everything below it; nothing below imports this layer."""
