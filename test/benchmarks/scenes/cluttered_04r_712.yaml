name: cluttered_04r_712
description: 'Generated (seed 712): 4 links among 12 random circles and convex polygons; random free start, the goal the tip
  of another random free configuration.'
robot:
  link_lengths: [1.002501, 0.9016, 0.969965, 1.125934]
obstacles:
- circle:
    center: [-0.626854, -1.062767]
    radius: 0.2403
- circle:
    center: [2.71885, 2.32932]
    radius: 0.332
- polygon:
  - [0.949592, -1.24703]
  - [1.007417, -0.972649]
  - [1.132889, -0.98158]
  - [1.119381, -1.153088]
- polygon:
  - [-2.041248, -0.482509]
  - [-2.183578, -0.466901]
  - [-2.13627, -0.320893]
  - [-1.923154, -0.3024]
  - [-1.886241, -0.428334]
- polygon:
  - [-0.745762, -1.998302]
  - [-0.972765, -1.976769]
  - [-0.885887, -1.74199]
  - [-0.876237, -1.739935]
  - [-0.814893, -1.73767]
- circle:
    center: [0.48967, 3.261644]
    radius: 0.3422
- polygon:
  - [0.69309, 0.833887]
  - [0.565396, 1.004377]
  - [0.541358, 1.06498]
  - [0.488689, 1.242572]
  - [0.530908, 1.24565]
  - [0.981759, 0.883457]
- circle:
    center: [0.59002, -2.221185]
    radius: 0.3463
- circle:
    center: [-0.832125, -0.262311]
    radius: 0.1525
- polygon:
  - [-3.407271, -2.190274]
  - [-3.472798, -1.810979]
  - [-3.103432, -1.920042]
  - [-3.239937, -2.084889]
- polygon:
  - [-2.17875, -0.918714]
  - [-2.403299, -0.886127]
  - [-2.192378, -0.695249]
  - [-2.117737, -0.649988]
- circle:
    center: [0.530325, 1.847089]
    radius: 0.2108
start: [1.100718, 0.63819, 0.4932, 1.260173]
goal: [3.658491, 0.604706]
goal_tolerance: 0.02
proof: 'unlabelled: the adaptive whole-box grid (to depth 6, 20000000 cells) decides neither way and the N = 64 grid BFS found
  no path, which proves nothing for the continuous problem (torus_octree, grid_baseline)'
