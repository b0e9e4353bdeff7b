# The paper's 5R arm among polygons (the default configuration of the README and the demo).
# ros2 run fibration_ros fibration_node --ros-args --params-file config/paper_5r.yaml
# "/**" matches the node under any name or namespace it is remapped to.
/**:
  ros__parameters:
    link_lengths: [1.0, 1.0, 0.8, 0.6, 0.4]
    joint_names: [joint1, joint2, joint3, joint4, joint5]
    link_radius: 0.0
    base_frame: base_link
    # package:// resolves through the ament index (or this venv's share/ when pip-installed)
    obstacles_file: package://fibration_ros/config/paper_5r_scenario.yaml
    goal: [-2.2, -1.6]
    goal_tolerance: 0.02
    goal_orientation_tolerance: 0.02   # rad, for ~/goal_pose
    goal_joint_tolerance: 0.01         # rad per joint, for ~/goal_joints
    base_grid: 256
    lattice_cell: 0.04
    fiber_samples: 64
    search_step: 0.05
    auto_replan: false
    max_joint_velocity: 1.0
    obstacles_durability: volatile
    planning_timeout: 5.0
