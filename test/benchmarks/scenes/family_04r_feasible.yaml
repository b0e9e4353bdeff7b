name: family_04r_feasible
description: 'Generated (seed 104): 4 links, total length 4.0 m, 8 random circles and convex polygons accepted only if the
  straight joint-space motion from the start to a goal configuration keeps 0.05 m clear of them. Feasible by construction.'
expect: feasible
robot:
  link_lengths: [1.150123, 1.090798, 0.89791, 0.861169]
obstacles:
- polygon:
  - [1.602243, -1.903752]
  - [1.442878, -1.62085]
  - [1.719562, -1.657824]
  - [1.697999, -1.835622]
- polygon:
  - [2.174879, 2.708298]
  - [2.014363, 2.712188]
  - [1.976259, 2.739345]
  - [2.103478, 2.878992]
  - [2.121794, 2.87475]
  - [2.171814, 2.845669]
- polygon:
  - [1.134169, -1.390015]
  - [0.927034, -1.339259]
  - [0.956593, -1.137244]
  - [1.204991, -1.060074]
  - [1.410119, -1.349192]
- circle:
    center: [-0.029959, -2.175644]
    radius: 0.2217
- circle:
    center: [1.321922, 0.125045]
    radius: 0.2233
- circle:
    center: [0.840821, -1.838903]
    radius: 0.3217
- polygon:
  - [0.267379, -2.274935]
  - [-0.133306, -2.188106]
  - [-0.180695, -1.976322]
  - [0.158368, -1.767241]
  - [0.359165, -2.024612]
- polygon:
  - [-1.709982, -1.562537]
  - [-1.689362, -1.359044]
  - [-1.374082, -1.236052]
  - [-1.397643, -1.539664]
start: [0.910631, 0.304666, 0.282226, -0.104533]
goal: [-3.8329, 0.863532]
goal_tolerance: 0.02
