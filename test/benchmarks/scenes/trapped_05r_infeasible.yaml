name: trapped_05r_infeasible
description: 'Generated (seed 505): 5 links, total length 4.0 m. Two posts at radius 0.512 pin link 1 to a 0.70 rad sector;
  the goal, on the far side, is 1.615 m beyond what links 2..5 reach from any point link 1''s tip can be. Plus 0 random obstacles.
  Infeasible by construction. Plus 20 circles hugging the start arm.'
expect: infeasible
robot:
  link_lengths: [0.854078, 0.810007, 0.604486, 0.898663, 0.832766]
obstacles:
- circle:
    center: [0.491565, -0.144794]
    radius: 0.102489
- circle:
    center: [0.469249, 0.20593]
    radius: 0.102489
- circle:
    center: [0.691181, 0.209354]
    radius: 0.0822
- circle:
    center: [0.818785, 0.01491]
    radius: 0.086758
- circle:
    center: [0.203234, 0.128495]
    radius: 0.059658
- circle:
    center: [0.616586, -0.030591]
    radius: 0.088158
- circle:
    center: [1.359797, 0.150828]
    radius: 0.053951
- circle:
    center: [1.503269, -0.045651]
    radius: 0.07065
- circle:
    center: [1.240401, 0.204147]
    radius: 0.088872
- circle:
    center: [1.240951, -0.038677]
    radius: 0.098528
- circle:
    center: [1.889413, 0.260035]
    radius: 0.089103
- circle:
    center: [2.202754, 0.135468]
    radius: 0.095732
- circle:
    center: [2.046254, 0.324527]
    radius: 0.094323
- circle:
    center: [2.11742, 0.100851]
    radius: 0.080782
- circle:
    center: [2.47365, 0.595166]
    radius: 0.072545
- circle:
    center: [2.620707, 0.497828]
    radius: 0.043388
- circle:
    center: [2.639848, 0.739709]
    radius: 0.099927
- circle:
    center: [2.875241, 0.655872]
    radius: 0.055943
- circle:
    center: [3.125478, 1.468577]
    radius: 0.070079
- circle:
    center: [3.329867, 1.395663]
    radius: 0.088478
- circle:
    center: [2.969806, 1.2079]
    radius: 0.086649
- circle:
    center: [3.071376, 0.939618]
    radius: 0.05837
start: [0.158499, -0.275778, 0.489505, 0.282089, 0.484216]
goal: [-3.942028, -0.250831]
goal_tolerance: 0.02
