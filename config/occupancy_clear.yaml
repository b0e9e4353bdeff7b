name: occupancy_clear
description: 'A 3R arm in a workcell mapped by a sensor beside it (test/occupancy_maps.py, family clear,
  seed 4): feasible: a motion clear of every occupied and unknown cell.'
robot:
  link_lengths:
  - 1.0
  - 0.8
  - 0.6
  link_radius: 0.02
obstacles: []
occupancy:
  map: occupancy_clear_map.yaml
unknown_space: two_sided
start:
- 2.992327
- -2.633685
- 0.674537
goal:
- 1.286
- -1.2622
goal_tolerance: 0.05
