# The paper's 3R arm among circles.
# ros2 run fibration_ros fibration_node --ros-args --params-file config/paper_3r.yaml
# "/**" matches the node under any name or namespace it is remapped to.
/**:
  ros__parameters:
    link_lengths: [1.0, 1.0, 0.6]
    joint_names: [joint1, joint2, joint3]
    link_radius: 0.0
    base_frame: base_link
    # package:// resolves through the ament index (or this venv's share/ when pip-installed)
    obstacles_file: package://fibration_ros/config/paper_3r_scenario.yaml
    goal: [-1.6, -1.0]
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
