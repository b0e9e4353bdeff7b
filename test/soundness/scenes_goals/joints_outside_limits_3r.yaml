name: joints_outside_limits_3r
description: 'joint 2 limited to [-2.5, 2.5], the goal asks for 2.6 +- 0.01: no configuration inside the limits is
  within the tolerance of the goal.'
expect: infeasible
robot:
  link_lengths: [1.0, 1.0, 0.6]
  joint_names: [joint1, joint2, joint3]
  joint_limits: [null, [-2.5, 2.5], null]
obstacles:
  - circle: {center: [1.0, 0.0], radius: 0.2}
start: [1.0, 1.0, 0.5]
goal_joints: [0.5, 2.6, 0.0]
goal_joint_tolerance: 0.01
