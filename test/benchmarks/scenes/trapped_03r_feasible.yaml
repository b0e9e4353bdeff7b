name: trapped_03r_feasible
description: 'Generated (seed 403): 3 links; circles hug the start arm 0.015-0.04 m from its links, kept only where the straight
  joint-space motion to a goal configuration stays 0.01 m clear. Feasible by construction (16 obstacles).'
expect: feasible
robot:
  link_lengths: [1.178314, 1.589493, 1.232193]
obstacles:
- circle:
    center: [-0.65414, 0.045955]
    radius: 0.086614
- circle:
    center: [-0.865368, 0.115041]
    radius: 0.057082
- circle:
    center: [-1.937201, 0.232194]
    radius: 0.08655
- circle:
    center: [-2.330833, 0.279318]
    radius: 0.077181
- circle:
    center: [-3.490653, 0.571167]
    radius: 0.073214
- circle:
    center: [-3.635954, 0.639099]
    radius: 0.066558
- circle:
    center: [-0.490818, -3.330717]
    radius: 0.2733
- polygon:
  - [2.350401, 1.143696]
  - [2.339659, 1.17136]
  - [2.346155, 1.272711]
  - [2.479197, 1.207818]
  - [2.494999, 1.149259]
- polygon:
  - [0.682743, -2.373937]
  - [0.616292, -2.089635]
  - [0.858305, -1.990703]
  - [1.020939, -2.215211]
- circle:
    center: [2.852528, 1.816874]
    radius: 0.2977
- polygon:
  - [-0.457792, -2.813548]
  - [-0.495865, -2.805403]
  - [-0.490916, -2.512575]
  - [-0.386797, -2.474724]
  - [-0.077392, -2.587461]
  - [0.020585, -2.808576]
- circle:
    center: [1.580144, -2.347843]
    radius: 0.216
- polygon:
  - [-0.287571, -2.045889]
  - [-0.254549, -1.977926]
  - [-0.116892, -1.876779]
  - [-0.058318, -1.893057]
  - [-0.100706, -1.981003]
- circle:
    center: [1.07698, -3.206296]
    radius: 0.3468
- polygon:
  - [4.033465, 0.562924]
  - [3.794342, 0.648057]
  - [3.587118, 0.951388]
  - [3.970489, 0.987247]
  - [4.033589, 0.680435]
- circle:
    center: [3.585106, -1.437701]
    radius: 0.2067
start: [2.905991, 0.13758, -0.221978]
goal: [1.541619, 3.481389]
goal_tolerance: 0.02
