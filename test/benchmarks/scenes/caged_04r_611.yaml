name: caged_04r_611
description: 'Generated (seed 611): 4 links; links 1..3 hemmed in by circles near the start, the last link between two posts
  beside its pivot; the goal is the tip of a random free configuration at least 1 m from the start''s tip.'
expect: infeasible
robot:
  link_lengths: [1.098198, 1.13467, 0.938419, 0.828713]
obstacles:
- circle:
    center: [0.614005, -0.018992]
    radius: 0.059753
- circle:
    center: [0.913078, -0.257364]
    radius: 0.05368
- circle:
    center: [1.411839, 0.199856]
    radius: 0.062703
- circle:
    center: [2.178629, -0.114418]
    radius: 0.096902
- circle:
    center: [1.962774, -0.139671]
    radius: 0.054933
- circle:
    center: [2.086057, -0.721452]
    radius: 0.096297
- circle:
    center: [1.836753, -0.659875]
    radius: 0.096297
start: [-0.193488, 0.903854, -2.114191, -0.590259]
goal: [1.091517, -2.216837]
goal_tolerance: 0.02
proof: adaptive whole-box conservative grid, decided at depth 5 (torus_octree)
