name: ompl_corridor_10
description: 'OMPL PlanarManipulator ''corridor'': unit chain, base at (0, gap/2), world box [0, 1.25]^2. Rebuilt with the
  base moved to the origin (everything shifted by -base); the world box becomes a frame obstacle 1 cm outside the box (OMPL
  only requires the joints, not the links'' interiors, to stay in the box, and the base sits on its edge); OMPL''s joint limits
  [-pi, pi] and self-collision are dropped (our links do not self-collide, joints are continuous); the start is OMPL''s (all
  joints 1e-7) and the goal is its end-effector position, tolerance 1e-3 as in the demo raised to 0.01.'
robot:
  link_lengths: [0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1]
obstacles:
- polygon:
  - [0.0, 0.184301]
  - [0.256399, 0.184301]
  - [0.256399, 0.697098]
  - [0.0, 0.697098]
- polygon:
  - [0.625, 0.184301]
  - [1.25, 0.184301]
  - [1.25, 0.697098]
  - [0.625, 0.697098]
- polygon:
  - [-0.21, -0.394301]
  - [1.46, -0.394301]
  - [1.46, 1.275699]
  - [-0.21, 1.275699]
  holes:
  - - [-0.01, -0.194301]
    - [1.26, -0.194301]
    - [1.26, 1.075699]
    - [-0.01, 1.075699]
start: [1.0e-07, 1.0e-07, 1.0e-07, 1.0e-07, 1.0e-07, 1.0e-07, 1.0e-07, 1.0e-07, 1.0e-07, 1.0e-07]
goal: [0.59375, 0.3156995]
goal_tolerance: 0.01
