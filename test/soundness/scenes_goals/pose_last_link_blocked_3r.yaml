name: pose_last_link_blocked_3r
description: 'the tip asked at (1.5, 0) with the last link pointing along +x: the link then runs from (0.9, 0)
  to (1.5, 0) through the circle about (1, 0) of radius 0.2. Proof: its point 0.5 m from the tip is (1, 0); within
  the tolerances (0.02 m, 0.02 rad) that point moves at most 0.02 + 0.5 x 0.02 = 0.03 m, still inside the circle.'
expect: infeasible
robot:
  link_lengths: [1.0, 1.0, 0.6]
  joint_names: [joint1, joint2, joint3]
obstacles:
  - circle: {center: [1.0, 0.0], radius: 0.2}
start: [1.0, 1.0, 0.5]
goal: {x: 1.5, y: 0.0, theta: 0.0}
goal_tolerance: 0.02
goal_orientation_tolerance: 0.02
