# The paper's 5R scene in the scenario format (docs/scenario_format.md). paper_5r.yaml loads it as
# obstacles_file: the node takes only its obstacles (static ones, kept by ~/clear_obstacles);
# fibration-plan takes all of it.
name: paper_5r
description: 5R arm (l = 1.0, 1.0, 0.8, 0.6, 0.4) among polygons, after the paper's second experiment. Feasible.
expect: feasible
robot:
  link_lengths: [1.0, 1.0, 0.8, 0.6, 0.4]
  joint_names: [joint1, joint2, joint3, joint4, joint5]
obstacles:
  - polygon: [[1.6, 0.4], [2.4, 0.4], [2.4, 1.2], [1.6, 1.2]]
  - polygon: [[-0.6, 1.8], [0.4, 1.6], [0.2, 2.4], [-0.5, 2.5]]
  - polygon: [[-2.6, -0.4], [-1.8, -0.6], [-1.6, 0.3], [-2.3, 0.5]]
  - polygon: [[0.6, -2.2], [1.4, -1.9], [1.1, -1.2], [0.5, -1.4]]
  - polygon: [[2.2, -1.4], [3.0, -1.0], [2.7, -0.4]]
start: [0.5, 0.6, 0.5, 0.4, 0.2]
goal: [-2.2, -1.6]
goal_tolerance: 0.02
