# paper_5r.yaml's scene with a tool-pose goal: the tip at (-2.2, -1.6) with the last link at an
# absolute angle of -2.6558 rad (the pose the point goal's answer ends in). fibration-plan reads it;
# the node takes a pose goal on ~/goal_pose.
name: paper_5r_goal_pose
description: the paper's 5R arm asked for a tool pose (tip and last-link angle) it reaches. Feasible (a verified
  trajectory ends there).
expect: feasible
robot:
  link_lengths: [1.0, 1.0, 0.8, 0.6, 0.4]
  joint_names: [joint1, joint2, joint3, joint4, joint5]
obstacles:
  - polygon: [[1.6, 0.4], [2.4, 0.4], [2.4, 1.2], [1.6, 1.2]]
  - polygon: [[-0.6, 1.8], [0.4, 1.6], [0.2, 2.4], [-0.5, 2.5]]
  - polygon: [[-2.6, -0.4], [-1.8, -0.6], [-1.6, 0.3], [-2.3, 0.5]]
  - polygon: [[0.6, -2.2], [1.4, -1.9], [1.1, -1.2], [0.5, -1.4]]
  - polygon: [[2.2, -1.4], [3.0, -1.0], [2.7, -0.4]]
start: [0.5, 0.6, 0.5, 0.4, 0.2]
goal: {x: -2.2, y: -1.6, theta: -2.6558}
goal_tolerance: 0.02
goal_orientation_tolerance: 0.02
