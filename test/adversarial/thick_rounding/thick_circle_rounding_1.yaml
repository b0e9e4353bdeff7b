name: r4_thick_circle_rounding_1
description: 'planner answered feasible: its only point, the start q = [0, 0] (link
  2''s tip exactly at (1, 0)), collides: in exact rational arithmetic on these floats
  |tip - centre|^2 - (R + r)^2 = -2.551e-09 m^2, the tip is 1.56e-13 m inside the
  circle grown by the link radius; the float distance at an 8192 m radius rounds by
  ~ulp(8192) = 9e-13 m, far above rounding_bound (4.4e-15 m)'
robot:
  link_lengths:
  - 0.5
  - 0.5
  link_radius: 0.01
  joint_limits:
  - null
  - null
obstacles:
- circle:
    center:
    - 8192.920254886245
    - 36.14605904484587
    radius: 8191.99
start:
- 0.0
- 0.0
goal:
- 0.97
- 0.0
goal_tolerance: 0.05
