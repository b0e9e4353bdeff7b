name: family_20r_feasible
description: 'Generated (seed 120): 20 links, total length 4.0 m, 8 random circles and convex polygons accepted only if the
  straight joint-space motion from the start to a goal configuration keeps 0.05 m clear of them. Feasible by construction.'
expect: feasible
robot:
  link_lengths: [0.232682, 0.167725, 0.183543, 0.216398, 0.210177, 0.208944, 0.207366, 0.193498, 0.24293, 0.215636, 0.165736,
    0.201545, 0.191268, 0.178978, 0.208727, 0.192464, 0.205307, 0.169815, 0.172903, 0.234358]
obstacles:
- circle:
    center: [-2.319182, -0.144731]
    radius: 0.1251
- polygon:
  - [2.589706, -2.938094]
  - [2.302947, -2.822501]
  - [2.411193, -2.467027]
  - [2.634337, -2.480248]
  - [2.701447, -2.779386]
  - [2.686143, -2.812631]
- polygon:
  - [-2.1243, -2.947435]
  - [-2.142267, -2.849454]
  - [-2.155766, -2.771925]
  - [-2.032617, -2.756154]
  - [-1.92601, -2.919708]
- circle:
    center: [-0.687806, 1.176374]
    radius: 0.1565
- circle:
    center: [-2.74293, 0.741374]
    radius: 0.2319
- circle:
    center: [-3.268121, 0.297142]
    radius: 0.2401
- circle:
    center: [-3.37529, 1.227427]
    radius: 0.3436
- circle:
    center: [1.000134, 3.30838]
    radius: 0.2854
start: [-1.979056, -0.39609, -0.104108, -0.338402, 0.472587, 0.128325, 0.151655, -0.122516, 0.329601, -0.155123, -0.461614,
  0.499239, 0.207926, -0.237351, -0.570845, -0.432684, -0.129893, -0.295856, -0.256739, -0.301581]
goal: [0.072975, 2.55457]
goal_tolerance: 0.02
