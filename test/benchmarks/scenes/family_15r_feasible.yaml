name: family_15r_feasible
description: 'Generated (seed 115): 15 links, total length 4.0 m, 8 random circles and convex polygons accepted only if the
  straight joint-space motion from the start to a goal configuration keeps 0.05 m clear of them. Feasible by construction.'
expect: feasible
robot:
  link_lengths: [0.301729, 0.290717, 0.284069, 0.314995, 0.223396, 0.236464, 0.293165, 0.269059, 0.247573, 0.271598, 0.240102,
    0.243481, 0.274467, 0.23783, 0.271354]
obstacles:
- polygon:
  - [-0.243594, 3.124748]
  - [-0.3878, 3.161414]
  - [-0.189453, 3.627448]
  - [0.039669, 3.637793]
  - [0.100964, 3.408137]
- circle:
    center: [2.19447, 0.116495]
    radius: 0.3331
- polygon:
  - [-0.519309, 3.187652]
  - [-0.614514, 3.236835]
  - [-0.634523, 3.349754]
  - [-0.560997, 3.534179]
  - [-0.500374, 3.600799]
  - [-0.272251, 3.803954]
  - [-0.197862, 3.626188]
- polygon:
  - [2.112814, -0.572019]
  - [1.897412, -0.546962]
  - [1.893476, -0.379406]
  - [2.128672, -0.262308]
  - [2.126119, -0.536373]
- circle:
    center: [-0.399172, 1.918621]
    radius: 0.2686
- circle:
    center: [1.021329, 0.945553]
    radius: 0.2776
- circle:
    center: [0.201694, 2.347904]
    radius: 0.1434
- circle:
    center: [-0.655912, 3.404865]
    radius: 0.3313
start: [-1.5707, 0.152325, 0.423527, 0.458663, 0.18646, -0.330789, -0.111886, 0.476363, -0.273102, 0.453054, -0.590332, -0.595555,
  0.107558, -0.567116, 0.478593]
goal: [-0.944719, 2.493529]
goal_tolerance: 0.02
