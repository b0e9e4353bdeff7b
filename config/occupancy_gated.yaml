name: occupancy_gated
description: 'A 3R arm in a workcell mapped by a sensor beside it (test/occupancy_maps.py, family gated,
  seed 1): unknown, depends_on_unknown_space: the ring''s opening towards the arm is unseen; a motion
  exists through it if it is free, none if it is occupied.'
robot:
  link_lengths:
  - 1.0
  - 0.8
  - 0.6
  link_radius: 0.02
obstacles: []
occupancy:
  map: occupancy_gated_map.yaml
unknown_space: two_sided
start:
- -2.235811
- 2.818948
- -1.182298
goal:
- 1.6197
- -0.8468
goal_tolerance: 0.05
