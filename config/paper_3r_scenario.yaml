# The paper's 3R scene in the scenario format (docs/scenario_format.md). paper_3r.yaml loads it as
# obstacles_file: the node takes only its obstacles (static ones, kept by ~/clear_obstacles);
# fibration-plan takes all of it.
name: paper_3r
description: 3R arm (l = 1.0, 1.0, 0.6) among circles, after the paper's first experiment. Feasible.
expect: feasible
robot:
  link_lengths: [1.0, 1.0, 0.6]
  joint_names: [joint1, joint2, joint3]
obstacles:
  - circle: {center: [0.0, 1.55], radius: 0.35}
  - circle: {center: [1.45, 0.9], radius: 0.3}
  - circle: {center: [-1.3, 0.7], radius: 0.3}
  - circle: {center: [0.9, -1.5], radius: 0.3}
start: [0.3, 1.2, 0.5]
goal: [-1.6, -1.0]
goal_tolerance: 0.02
