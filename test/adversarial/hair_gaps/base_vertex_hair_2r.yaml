name: base_vertex_hair_2r
description: 'a notched polygon''s vertex 1e-9 m from the base and joint 1 limited
  to 1e-8 rad: every configuration has clearance below 1e-9, so the whole-arm independent
  checker cannot resolve any motion; the planner''s answer (feasible, link 1 static)
  is proved per link (attack.per_link_motion_check). Any answer must survive attack.referee.'
robot:
  link_lengths:
  - 0.7378956820151059
  - 0.8738979754597929
  link_radius: 0.0
  joint_limits:
  - - -0.6070436280518045
    - -0.6070436180518044
  - - -0.9146056525984996
    - 5.367579654581086
obstacles:
- circle:
    center:
    - 0.5559794712908029
    - 0.8435185648608325
    radius: 0.3303257050374475
- polygon:
  - - -0.06127944097361924
    - -0.046922826463537744
  - - 0.06127943940234445
    - 0.046922827700912266
  - - -0.01751570792955887
    - 0.16165226714024317
  - - -0.04196692366157321
    - 0.23928762219890737
  - - -0.13257191621078226
    - 0.2883950856261502
  - - -0.1515961345879258
    - 0.33014813125386266
  - - -0.3243550681659941
    - 0.0660732105657549
start:
- -0.6070436180518044
- 1.1498519585552902
goal:
- 1.467380399267546
- -0.2731837121224723
goal_tolerance: 0.01
