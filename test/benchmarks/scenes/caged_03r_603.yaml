name: caged_03r_603
description: 'Generated (seed 603): 3 links; links 1..2 hemmed in by circles near the start, the last link between two posts
  beside its pivot; the goal is the tip of a random free configuration at least 1 m from the start''s tip.'
robot:
  link_lengths: [1.300962, 1.408834, 1.290204]
obstacles:
- circle:
    center: [0.879578, -0.430769]
    radius: 0.049037
- circle:
    center: [0.564489, -0.434567]
    radius: 0.071146
- circle:
    center: [0.579768, -0.840279]
    radius: 0.082399
- circle:
    center: [0.752643, -0.615659]
    radius: 0.059206
- circle:
    center: [0.131429, -1.014276]
    radius: 0.133216
- circle:
    center: [-0.124037, -1.220701]
    radius: 0.133216
start: [-0.526149, -2.478374, 2.224034]
goal: [2.849753, 1.336184]
goal_tolerance: 0.02
proof: 'unlabelled: the whole-torus conservative grid (160 cells per joint) decides neither way (test/torus_oracle.py as on
  branch lift at 17738c4) (torus_oracle)'
