name: joints_in_collision_3r
description: 'a joint goal with the arm straight along +x: link 1 ends at the centre of the circle about (1, 0)
  (radius 0.2). Proof: a joint change of at most 0.01 rad moves a point of link 1 by at most 0.01 x l1 = 0.01 m, and
  the point (1, 0) lies 0.2 m inside the circle: every configuration within the tolerance collides.'
expect: infeasible
robot:
  link_lengths: [1.0, 1.0, 0.6]
  joint_names: [joint1, joint2, joint3]
obstacles:
  - circle: {center: [1.0, 0.0], radius: 0.2}
start: [1.0, 1.0, 0.5]
goal_joints: [0.0, 0.0, 0.0]
goal_joint_tolerance: 0.01
