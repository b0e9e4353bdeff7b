name: search_checker_crossing_2r
description: 'SearchChecker''s even-odd ray test (float x-intercept) puts the base,
  2.28e-12 m outside a long edge (exact rational distance), inside the triangle: the
  planner''s validity calls the start in collision (infeasible, start_in_collision)
  though the one-point trajectory [start] is free (independent checker: free, clearance
  > 1e-12; verify.ArmChecker: 1.8e-12 m)'
robot:
  link_lengths:
  - 1.0
  - 0.8
  link_radius: 0.0
  joint_limits:
  - null
  - null
obstacles:
- polygon:
  - - -9997.321198959891
    - -9999.482817641374
  - - 10000.0
    - -10000.0
  - - 9996.01431978416
    - 9998.175655892497
start:
- 2.356194490192345
- 0.3
goal:
- -1.4146981826933853
- 1.0803552353207728
goal_tolerance: 0.05
