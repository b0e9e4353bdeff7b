name: caged_gap_cell_3r
description: 'caged last link, posts 0.04 m (the default lattice cell) from the arm:
  the planner proves it at stage 3; torus_oracle.decide(scenario, 200) confirms (157
  s), so a feasible answer would be wrong'
expect: infeasible
robot:
  link_lengths:
  - 0.9777608034450112
  - 0.7821609963694846
  - 0.718014581236758
  link_radius: 0.0
  joint_limits:
  - null
  - null
  - null
obstacles:
- circle:
    center:
    - 0.41610993789649753
    - -0.6760351784392675
    radius: 0.07869992506942923
- circle:
    center:
    - 0.14823429886569034
    - -0.7831541723750788
    radius: 0.11568453069117944
- circle:
    center:
    - 0.9554230090115159
    - -0.6685144120707229
    radius: 0.0845815561449281
- circle:
    center:
    - 1.005104636522958
    - -0.9407510983066059
    radius: 0.10281678392443534
- circle:
    center:
    - 0.8939640897426284
    - -0.5228801286008928
    radius: 0.08651388524671302
- circle:
    center:
    - 1.144583599774024
    - -0.4242092696712835
    radius: 0.1150718273320395
start:
- -1.190390559076112
- 1.370898406505023
- 1.7653588151890123
goal:
- 1.3219078502020685
- -1.321696931151002
goal_tolerance: 0.02
