name: ompl_constricted_10
description: 'OMPL PlanarManipulator ''constricted'': unit chain, base at (0, 0.5), the first half of the chain in a 2/n wide
  channel, a plate separating start and goal. Same changes as ''corridor''.'
robot:
  link_lengths: [0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1]
obstacles:
- polygon:
  - [0.0, -0.5]
  - [0.5, -0.5]
  - [0.5, -0.1]
  - [0.0, -0.1]
- polygon:
  - [0.0, 0.1]
  - [0.5, 0.1]
  - [0.5, 0.75]
  - [0.0, 0.75]
- polygon:
  - [0.7, 0.1]
  - [1.0, 0.1]
  - [1.0, 0.2]
  - [0.7, 0.2]
- polygon:
  - [-0.21, -0.71]
  - [1.46, -0.71]
  - [1.46, 0.96]
  - [-0.21, 0.96]
  holes:
  - - [-0.01, -0.51]
    - [1.26, -0.51]
    - [1.26, 0.76]
    - [-0.01, 0.76]
start: [1.0e-07, 1.0e-07, 1.0e-07, 1.0e-07, 1.0e-07, 1.0e-07, 1.0e-07, 1.0e-07, 1.0e-07, 1.0e-07]
goal: [0.75, 0.3]
goal_tolerance: 0.01
