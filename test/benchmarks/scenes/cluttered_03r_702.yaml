name: cluttered_03r_702
description: 'Generated (seed 702): 3 links among 13 random circles and convex polygons; random free start, the goal the tip
  of another random free configuration.'
expect: feasible
robot:
  link_lengths: [1.230972, 1.271441, 1.497587]
obstacles:
- circle:
    center: [-2.24055, -0.894886]
    radius: 0.1896
- circle:
    center: [1.357466, -2.840762]
    radius: 0.3
- polygon:
  - [-0.687803, -0.631447]
  - [-0.842641, -0.60749]
  - [-0.82234, -0.485358]
  - [-0.706653, -0.492739]
- circle:
    center: [1.535466, 1.55743]
    radius: 0.2975
- polygon:
  - [-3.306361, 0.66589]
  - [-3.405984, 0.682479]
  - [-3.542357, 0.861444]
  - [-3.513665, 0.997703]
  - [-2.909082, 1.055706]
- circle:
    center: [1.030415, -3.504168]
    radius: 0.2752
- circle:
    center: [-1.300499, -0.310022]
    radius: 0.305
- polygon:
  - [-1.160287, 1.064793]
  - [-1.345021, 1.277944]
  - [-1.214664, 1.357063]
  - [-1.10562, 1.382863]
  - [-1.084264, 1.139632]
- polygon:
  - [0.360171, 0.407687]
  - [0.262593, 0.490667]
  - [0.249523, 0.537649]
  - [0.34194, 0.596482]
  - [0.467834, 0.544974]
- polygon:
  - [0.299021, -2.045083]
  - [-0.03808, -1.628235]
  - [0.014878, -1.521679]
  - [0.153542, -1.537022]
  - [0.478975, -1.753212]
- circle:
    center: [0.858852, -0.879469]
    radius: 0.3144
- polygon:
  - [-2.219513, 0.903806]
  - [-2.426702, 0.911469]
  - [-2.472303, 0.973912]
  - [-2.478713, 1.080049]
  - [-2.403022, 1.098946]
  - [-2.230611, 1.054634]
- circle:
    center: [1.873856, -0.762588]
    radius: 0.2762
start: [1.53692, 1.124424, 0.597572]
goal: [1.204046, -0.844787]
goal_tolerance: 0.02
proof: full-grid BFS (N = 64) found a path the independent checker accepts (grid_baseline)
