name: wide_limit_3r
description: joint 1 limited to [-5, 5] (wider than 2 pi), the start near its lower
  end
expect: feasible
robot:
  link_lengths:
  - 1.0
  - 0.8
  - 0.5
  link_radius: 0.0
  joint_limits:
  - - -5.0
    - 5.0
  - null
  - null
obstacles:
- circle:
    center:
    - 0.0
    - 1.6
    radius: 0.3
start:
- -4.5
- 0.2
- 0.1
goal:
- -0.8322936730942848
- 1.8185948536513634
goal_tolerance: 0.02
