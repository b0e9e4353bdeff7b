name: pose_from_above_3r
description: the same tip point as pose_last_link_blocked_3r, the last link pointing down (-pi/2), coming from
  above the circle. Feasible (a verified trajectory ends there).
expect: feasible
robot:
  link_lengths: [1.0, 1.0, 0.6]
  joint_names: [joint1, joint2, joint3]
obstacles:
  - circle: {center: [1.0, 0.0], radius: 0.2}
start: [1.0, 1.0, 0.5]
goal: {x: 1.5, y: 0.0, theta: -1.5707963}
goal_tolerance: 0.02
goal_orientation_tolerance: 0.02
