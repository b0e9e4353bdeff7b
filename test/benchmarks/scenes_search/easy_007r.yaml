name: easy_007r
description: 'Generated (seed 1007): 7 links, total length 4.0 m, 8 random circles and convex polygons accepted only if the
  straight joint-space motion from the start to a goal configuration keeps 0.05 m clear of them. Feasible by construction.'
expect: feasible
robot:
  link_lengths: [0.469079, 0.637747, 0.598555, 0.497472, 0.5863, 0.655719, 0.555129]
obstacles:
- circle:
    center: [1.293858, -0.462709]
    radius: 0.1629
- polygon:
  - [-1.595264, -3.148069]
  - [-1.594406, -3.053699]
  - [-1.47924, -2.887831]
  - [-1.459307, -2.906155]
  - [-1.368726, -3.008561]
  - [-1.339306, -3.083271]
  - [-1.359979, -3.112383]
- polygon:
  - [-0.500174, -2.74512]
  - [-0.543141, -2.652796]
  - [-0.51273, -2.454441]
  - [-0.236473, -2.51119]
  - [-0.288281, -2.64147]
- polygon:
  - [1.668641, -1.543901]
  - [1.459276, -1.481239]
  - [1.622031, -1.457256]
  - [1.981915, -1.452069]
- circle:
    center: [2.514237, -1.90568]
    radius: 0.2605
- circle:
    center: [2.757472, -1.32784]
    radius: 0.2096
- circle:
    center: [-1.105637, -2.726408]
    radius: 0.275
- polygon:
  - [-1.656135, -1.412537]
  - [-2.16929, -1.337887]
  - [-2.119289, -1.007801]
  - [-1.689959, -0.993592]
start: [2.969388, -0.170412, -0.548449, 0.379732, -0.018149, 0.370769, 0.071607]
goal: [2.773907, 2.437461]
goal_tolerance: 0.02
