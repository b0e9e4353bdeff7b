name: cluttered_04r_711
description: 'Generated (seed 711): 4 links among 13 random circles and convex polygons; random free start, the goal the tip
  of another random free configuration.'
expect: feasible
robot:
  link_lengths: [0.955467, 0.874811, 1.1127, 1.057023]
obstacles:
- polygon:
  - [0.77404, -0.668593]
  - [0.77852, -0.424593]
  - [0.780305, -0.362368]
  - [1.204446, -0.308962]
  - [1.158431, -0.635001]
- polygon:
  - [-1.045223, 3.438377]
  - [-1.210382, 3.471796]
  - [-1.326944, 3.76281]
  - [-1.070887, 3.771849]
  - [-0.989307, 3.623368]
- circle:
    center: [-1.195709, 0.001262]
    radius: 0.2201
- polygon:
  - [0.921565, 1.505752]
  - [0.818607, 1.542107]
  - [0.823591, 1.839054]
  - [1.05968, 1.553443]
  - [1.03786, 1.511588]
- polygon:
  - [-1.761298, -1.722751]
  - [-1.715217, -1.519605]
  - [-1.581396, -1.643695]
  - [-1.612626, -1.705667]
- circle:
    center: [0.739575, -1.285821]
    radius: 0.1968
- circle:
    center: [1.893795, -0.535226]
    radius: 0.2114
- circle:
    center: [1.424882, 0.607496]
    radius: 0.2513
- circle:
    center: [-0.296699, 1.180312]
    radius: 0.2039
- circle:
    center: [1.297024, -0.243781]
    radius: 0.2282
- circle:
    center: [3.508267, 1.037761]
    radius: 0.3318
- circle:
    center: [-2.256852, 2.74026]
    radius: 0.1857
- circle:
    center: [2.844069, 0.468767]
    radius: 0.1378
start: [2.016885, 0.310859, -0.420267, -2.345011]
goal: [0.541013, -0.778455]
goal_tolerance: 0.02
proof: adaptive whole-box conservative grid, decided at depth 4 (torus_octree)
