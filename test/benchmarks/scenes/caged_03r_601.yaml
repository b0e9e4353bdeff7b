name: caged_03r_601
description: 'Generated (seed 601): 3 links; links 1..2 hemmed in by circles near the start, the last link between two posts
  beside its pivot; the goal is the tip of a random free configuration at least 1 m from the start''s tip.'
expect: infeasible
robot:
  link_lengths: [1.507397, 1.068486, 1.424117]
obstacles:
- circle:
    center: [-0.007326, 0.973019]
    radius: 0.094073
- circle:
    center: [0.25484, 1.395329]
    radius: 0.069054
- circle:
    center: [-0.71019, 1.200295]
    radius: 0.086827
- circle:
    center: [-0.523809, 1.470686]
    radius: 0.079651
- circle:
    center: [-1.127803, 0.82775]
    radius: 0.143929
- circle:
    center: [-1.419167, 1.035584]
    radius: 0.143929
start: [1.457943, 1.892403, 0.505076]
goal: [-3.750801, -0.81947]
goal_tolerance: 0.02
proof: whole-torus conservative grid, 160 cells per joint (test/torus_oracle.py as on branch lift at 17738c4) (torus_oracle)
