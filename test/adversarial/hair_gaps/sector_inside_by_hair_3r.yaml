name: sector_inside_by_hair_3r
description: 'joint 1 limited to a sector; the goal 9.5e-07 m inside the exact reach
  of links 2-3 stretched from the elbow arc''s nearer end (plus the tolerance): feasible
  (witness: that end, links 2-3 stretched at the goal), so a stage-1 proof would be
  wrong'
expect: feasible
robot:
  link_lengths:
  - 0.5857958567717101
  - 0.6806791523409411
  - 0.7840395094747917
  link_radius: 0.0
  joint_limits:
  - - -2.1217240800334842
    - 0.028645420180605896
  - null
  - null
obstacles: []
start:
- -0.12887195677294971
- -0.5566853118817012
- 2.762350973444458
goal:
- -0.7400787231454562
- 0.920923760866821
goal_tolerance: 0.02
