name: caged_04r_612
description: 'Generated (seed 612): 4 links; links 1..3 hemmed in by circles near the start, the last link between two posts
  beside its pivot; the goal is the tip of a random free configuration at least 1 m from the start''s tip.'
expect: infeasible
robot:
  link_lengths: [0.924374, 0.989393, 1.133198, 0.953035]
obstacles:
- circle:
    center: [0.637495, 0.139446]
    radius: 0.043093
- circle:
    center: [0.234332, -0.033364]
    radius: 0.045186
- circle:
    center: [1.364547, -0.506151]
    radius: 0.050181
- circle:
    center: [1.071324, -0.325801]
    radius: 0.06365
- circle:
    center: [1.509715, -0.975747]
    radius: 0.06405
- circle:
    center: [1.32612, -1.09872]
    radius: 0.074276
- circle:
    center: [1.249461, -2.142913]
    radius: 0.106243
- circle:
    center: [1.059887, -1.930915]
    radius: 0.106243
start: [0.119251, -1.175227, -0.443715, -1.202724]
goal: [-0.319149, -0.138905]
goal_tolerance: 0.02
proof: adaptive whole-box conservative grid, decided at depth 5 (torus_octree)
