name: cluttered_03r_703
description: 'Generated (seed 703): 3 links among 16 random circles and convex polygons; random free start, the goal the tip
  of another random free configuration.'
robot:
  link_lengths: [1.272062, 1.435523, 1.292416]
obstacles:
- polygon:
  - [-1.994271, 1.144311]
  - [-2.136239, 1.573438]
  - [-1.737358, 1.639791]
  - [-1.791425, 1.206915]
- polygon:
  - [0.696694, 2.201373]
  - [0.662057, 2.356797]
  - [0.703428, 2.566393]
  - [0.884975, 2.711985]
  - [1.026339, 2.260881]
- circle:
    center: [-0.674795, -1.363973]
    radius: 0.15
- polygon:
  - [-1.298031, 0.385173]
  - [-1.369626, 0.414358]
  - [-1.438824, 0.564245]
  - [-1.388131, 0.638956]
  - [-1.13764, 0.55367]
- circle:
    center: [0.975536, -0.382121]
    radius: 0.1974
- circle:
    center: [1.898288, -3.358914]
    radius: 0.3156
- circle:
    center: [1.043063, -0.089206]
    radius: 0.1206
- polygon:
  - [0.07738, -3.633404]
  - [-0.059521, -3.615429]
  - [-0.221349, -3.391707]
  - [0.12217, -3.326563]
  - [0.106579, -3.576573]
- circle:
    center: [-0.01706, -1.314164]
    radius: 0.2149
- circle:
    center: [-0.946586, -1.348189]
    radius: 0.1343
- polygon:
  - [1.110005, 0.072638]
  - [0.825561, 0.243028]
  - [0.830438, 0.598092]
  - [1.154217, 0.597658]
  - [1.174013, 0.187033]
- polygon:
  - [-1.386385, 2.190219]
  - [-1.425574, 2.281942]
  - [-1.318173, 2.395398]
  - [-1.268485, 2.37963]
- circle:
    center: [-2.958118, 1.590366]
    radius: 0.2152
- circle:
    center: [-0.724804, -1.871863]
    radius: 0.24
- polygon:
  - [-0.031602, -1.278278]
  - [-0.202156, -0.986268]
  - [0.040877, -0.850745]
  - [0.271627, -0.83829]
  - [0.1694, -1.105899]
  - [0.051334, -1.274673]
- circle:
    center: [2.34243, 0.969873]
    radius: 0.2875
start: [1.452362, 1.220688, -1.312001]
goal: [-1.119291, 0.436073]
goal_tolerance: 0.02
proof: 'unlabelled: the whole-torus conservative grid (160 cells per joint) decides neither way (test/torus_oracle.py as on
  branch lift at 17738c4) (torus_oracle)'
