name: trapped_05r_feasible
description: 'Generated (seed 405): 5 links; circles hug the start arm 0.015-0.04 m from its links, kept only where the straight
  joint-space motion to a goal configuration stays 0.01 m clear. Feasible by construction (24 obstacles).'
expect: feasible
robot:
  link_lengths: [0.87009, 0.664241, 0.812703, 0.868075, 0.784891]
obstacles:
- circle:
    center: [0.393152, 0.05999]
    radius: 0.082801
- circle:
    center: [0.716854, 0.254811]
    radius: 0.059966
- circle:
    center: [1.175391, 0.298957]
    radius: 0.079629
- circle:
    center: [1.151613, 0.327303]
    radius: 0.064698
- circle:
    center: [1.778782, 0.371573]
    radius: 0.080966
- circle:
    center: [1.655786, 0.383813]
    radius: 0.062113
- circle:
    center: [2.907846, 0.236188]
    radius: 0.052717
- circle:
    center: [2.542515, 0.356364]
    radius: 0.050503
- circle:
    center: [3.387082, -0.326607]
    radius: 0.074463
- circle:
    center: [3.137543, -0.00596]
    radius: 0.071571
- circle:
    center: [-1.323525, -0.931903]
    radius: 0.1784
- polygon:
  - [-2.17619, 1.905926]
  - [-2.152431, 1.986263]
  - [-2.032826, 1.999056]
  - [-1.994431, 1.919189]
- circle:
    center: [0.794066, -1.687128]
    radius: 0.3483
- circle:
    center: [-0.479972, -2.145921]
    radius: 0.282
- circle:
    center: [-1.279359, -0.45198]
    radius: 0.2491
- circle:
    center: [-1.34699, -1.293061]
    radius: 0.2616
- polygon:
  - [2.597653, -2.662619]
  - [2.354599, -2.5466]
  - [2.19963, -2.189598]
  - [2.637576, -2.135323]
- circle:
    center: [1.675056, -0.973297]
    radius: 0.2512
- polygon:
  - [-3.340974, 0.834673]
  - [-3.477169, 1.05683]
  - [-3.598159, 1.35361]
  - [-3.119953, 1.304909]
  - [-3.149771, 0.99967]
- circle:
    center: [-3.288368, -0.594862]
    radius: 0.2209
- circle:
    center: [1.091335, -2.701514]
    radius: 0.3132
- circle:
    center: [-1.24944, 1.248495]
    radius: 0.3193
- polygon:
  - [-0.412293, -1.414217]
  - [-0.45542, -1.41377]
  - [-0.593388, -1.298977]
  - [-0.455476, -1.200865]
  - [-0.370984, -1.367632]
- circle:
    center: [-2.100716, 0.339236]
    radius: 0.1481
start: [0.45827, -0.38171, 0.062777, -0.483899, -0.584303]
goal: [1.703582, 3.219048]
goal_tolerance: 0.02
