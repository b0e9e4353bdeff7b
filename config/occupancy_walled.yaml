name: occupancy_walled
description: 'A 3R arm in a workcell mapped by a sensor beside it (test/occupancy_maps.py, family ring,
  seed 1): infeasible: the goal lies in a closed ring of occupied cells, so no motion reaches it even
  with every unknown cell free.'
robot:
  link_lengths:
  - 1.0
  - 0.8
  - 0.6
  link_radius: 0.02
obstacles: []
occupancy:
  map: occupancy_walled_map.yaml
unknown_space: two_sided
start:
- -2.235811
- 2.818948
- -1.182298
goal:
- 1.6197
- -0.8468
goal_tolerance: 0.05
