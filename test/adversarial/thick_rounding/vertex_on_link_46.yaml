name: r4_vertex_on_link_46
description: 'independent checker: the only configuration collides: clearance 0 m'
robot:
  link_lengths:
  - 0.98708207660378
  - 0.8070931090057476
  link_radius: 0.0
  joint_limits:
  - null
  - null
obstacles:
- polygon:
  - - -0.7417498736322758
    - -0.6882235670440647
  - - -0.8124725283237035
    - -0.866687954314029
  - - -0.9202142609022401
    - -0.617500912352637
start:
- -2.473733436501479
- 1.3110360876768672
goal:
- -0.45469964567001653
- -1.3521185637958446
goal_tolerance: 0.02
