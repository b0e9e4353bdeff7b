name: caged_03r_602
description: 'Generated (seed 602): 3 links; links 1..2 hemmed in by circles near the start, the last link between two posts
  beside its pivot; the goal is the tip of a random free configuration at least 1 m from the start''s tip.'
robot:
  link_lengths: [1.138236, 1.446896, 1.414868]
obstacles:
- circle:
    center: [0.984919, 0.316782]
    radius: 0.071139
- circle:
    center: [0.617887, 0.03302]
    radius: 0.06875
- circle:
    center: [0.592185, -0.549214]
    radius: 0.069996
- circle:
    center: [0.425496, -0.451699]
    radius: 0.078903
- circle:
    center: [0.451435, -1.295659]
    radius: 0.143189
- circle:
    center: [0.14103, -1.538393]
    radius: 0.143189
start: [0.212986, -2.459774, 0.842691]
goal: [1.762822, 0.978478]
goal_tolerance: 0.02
proof: 'unlabelled: the whole-torus conservative grid (160 cells per joint) decides neither way (test/torus_oracle.py as on
  branch lift at 17738c4) (torus_oracle)'
