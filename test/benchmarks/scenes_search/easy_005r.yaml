name: easy_005r
description: 'Generated (seed 1005): 5 links, total length 4.0 m, 8 random circles and convex polygons accepted only if the
  straight joint-space motion from the start to a goal configuration keeps 0.05 m clear of them. Feasible by construction.'
expect: feasible
robot:
  link_lengths: [0.652048, 0.917707, 0.716264, 0.826265, 0.887716]
obstacles:
- circle:
    center: [-1.10487, -0.875267]
    radius: 0.2094
- circle:
    center: [2.520549, -2.315191]
    radius: 0.186
- circle:
    center: [-2.122739, -1.060267]
    radius: 0.1289
- circle:
    center: [2.781591, -0.102886]
    radius: 0.1644
- circle:
    center: [0.791335, -1.394246]
    radius: 0.1569
- polygon:
  - [-1.195754, -0.90395]
  - [-1.16574, -0.72419]
  - [-0.90013, -0.523125]
  - [-0.848861, -0.492937]
  - [-0.663237, -0.735338]
- polygon:
  - [-3.160778, 0.130059]
  - [-3.347606, 0.235558]
  - [-3.244133, 0.344308]
  - [-3.155624, 0.334615]
- polygon:
  - [-1.782523, -2.62182]
  - [-1.748694, -2.468111]
  - [-1.494056, -2.112133]
  - [-1.213702, -2.444647]
start: [2.793454, -0.405318, -0.003834, 0.260193, -0.191996]
goal: [2.596728, 2.930271]
goal_tolerance: 0.02
