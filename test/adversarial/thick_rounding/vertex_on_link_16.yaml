name: r4_vertex_on_link_16
description: 'independent checker: the only configuration collides: clearance -8.882e-16
  m'
robot:
  link_lengths:
  - 53.236726507629626
  - 61.72171932455964
  - 96.55530015897568
  link_radius: 1.0
  joint_limits:
  - null
  - null
  - null
obstacles:
- polygon:
  - - -45.067734771925366
    - -12.607491391785166
  - - -61.304175550825995
    - -42.5258774149141
  - - -15.149348748796434
    - -28.843932170685797
- circle:
    center:
    - -178.5535488861935
    - 169.68283996851687
    radius: 12.12133715492976
- circle:
    center:
    - 103.9286118784707
    - -196.85960875951517
    radius: 15.138991034903732
start:
- -0.22184783696247123
- -3.097180746771174
- 0.46561966177208447
goal:
- -101.39414848455499
- -28.26164754583943
goal_tolerance: 2.0
