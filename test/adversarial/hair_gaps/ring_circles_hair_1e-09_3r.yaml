name: ring_circles_hair_1e-09_3r
description: 'a ring of circles round the goal whose channels are 2 r + 1e-09 m wide;
  the last link slides in along a channel''s midline with clearance 5e-10 m (analytic
  witness, too thin for the sampling checker): feasible, so any proof is wrong'
expect: feasible
robot:
  link_lengths:
  - 0.6163894095744779
  - 0.6066110542114116
  - 1.1439810717600816
  link_radius: 0.05
  joint_limits:
  - null
  - null
  - null
obstacles:
- circle:
    center:
    - 1.1519163139857096
    - 0.5483571296463778
    radius: 0.08188214790581083
- circle:
    center:
    - 1.3415010385173094
    - 0.7317398891871988
    radius: 0.08188214790581083
- circle:
    center:
    - 1.316330766100081
    - 0.9943004758314469
    radius: 0.08188214790581083
- circle:
    center:
    - 1.0953592252441848
    - 1.1383254125760962
    radius: 0.08188214790581083
- circle:
    center:
    - 0.8449824932120895
    - 1.0553609844791239
    radius: 0.08188214790581083
- circle:
    center:
    - 0.7537393559785295
    - 0.8078810980634658
    radius: 0.08188214790581083
- circle:
    center:
    - 0.8903377569011814
    - 0.5822431554697972
    radius: 0.08188214790581083
start:
- 1.8067615699718635
- 2.6403967027650643
- -3.90278675373968
goal:
- 1.0563095642770122
- 0.8368868778933581
goal_tolerance: 0.02
