name: family_03r_infeasible
description: 'Generated (seed 203): 3 links, total length 4.0 m. Two posts at radius 0.925 pin link 1 to a 1.00 rad sector;
  the goal, on the far side, is 2.897 m beyond what links 2..3 reach from any point link 1''s tip can be. Plus 6 random obstacles.
  Infeasible by construction.'
expect: infeasible
robot:
  link_lengths: [1.542249, 1.300101, 1.15765]
obstacles:
- circle:
    center: [-0.537292, -0.753385]
    radius: 0.18507
- circle:
    center: [0.343651, -0.859171]
    radius: 0.18507
- circle:
    center: [-2.294239, 2.043094]
    radius: 0.1631
- polygon:
  - [-1.8115, 2.407763]
  - [-1.971352, 2.564372]
  - [-1.894619, 2.727377]
  - [-1.734709, 2.647945]
  - [-1.733707, 2.628131]
  - [-1.725948, 2.463286]
- polygon:
  - [-2.752996, 1.290266]
  - [-3.100126, 1.62068]
  - [-3.073349, 1.720329]
  - [-2.780965, 1.695649]
  - [-2.765814, 1.629079]
- circle:
    center: [3.014057, 0.259017]
    radius: 0.2658
- circle:
    center: [1.610692, -0.728815]
    radius: 0.3191
- polygon:
  - [-1.874449, 1.068411]
  - [-1.920301, 1.080494]
  - [-1.917414, 1.123234]
  - [-1.859425, 1.292973]
  - [-1.768521, 1.126943]
  - [-1.767881, 1.084098]
start: [-1.711536, 0.579403, 0.189199]
goal: [0.470945, 3.921825]
goal_tolerance: 0.02
