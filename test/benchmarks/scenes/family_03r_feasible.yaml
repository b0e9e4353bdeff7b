name: family_03r_feasible
description: 'Generated (seed 103): 3 links, total length 4.0 m, 8 random circles and convex polygons accepted only if the
  straight joint-space motion from the start to a goal configuration keeps 0.05 m clear of them. Feasible by construction.'
expect: feasible
robot:
  link_lengths: [1.3768, 1.324194, 1.299006]
obstacles:
- circle:
    center: [-2.510339, 1.891989]
    radius: 0.2444
- polygon:
  - [2.014957, -3.143835]
  - [1.851889, -2.893808]
  - [1.858139, -2.778886]
  - [2.028047, -2.883944]
- circle:
    center: [2.708442, 0.242449]
    radius: 0.2792
- polygon:
  - [2.032501, 0.742406]
  - [1.778841, 0.871632]
  - [1.689594, 0.938744]
  - [1.728754, 1.216898]
  - [1.90153, 1.284406]
- circle:
    center: [2.234725, 0.029411]
    radius: 0.2314
- circle:
    center: [1.616593, -2.973429]
    radius: 0.2386
- polygon:
  - [1.879051, -0.747506]
  - [1.695124, -0.525825]
  - [1.839061, -0.191893]
  - [2.207904, -0.236283]
  - [2.176124, -0.724383]
- circle:
    center: [0.821268, 1.020586]
    radius: 0.2048
start: [-1.325188, 0.429051, -0.475725]
goal: [-3.640439, 1.193811]
goal_tolerance: 0.02
