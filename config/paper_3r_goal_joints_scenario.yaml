# paper_3r.yaml's scene with a joint-configuration goal (the configuration the point goal's
# answer ends in). fibration-plan reads it; the node takes a joint goal on ~/goal_joints.
name: paper_3r_goal_joints
description: the paper's 3R arm asked for a joint configuration it reaches. Feasible (a verified trajectory ends
  there).
expect: feasible
robot:
  link_lengths: [1.0, 1.0, 0.6]
  joint_names: [joint1, joint2, joint3]
obstacles:
  - circle: {center: [0.0, 1.55], radius: 0.35}
  - circle: {center: [1.45, 0.9], radius: 0.3}
  - circle: {center: [-1.3, 0.7], radius: 0.3}
  - circle: {center: [0.9, -1.5], radius: 0.3}
start: [0.3, 1.2, 0.5]
goal_joints: [-1.6765, -1.7403, 0.7555]
goal_joint_tolerance: 0.01
