name: trapped_10r_infeasible
description: 'Generated (seed 510): 10 links, total length 4.0 m. Two posts at radius 0.262 pin link 1 to a 0.70 rad sector;
  the goal, on the far side, is 0.800 m beyond what links 2..10 reach from any point link 1''s tip can be. Plus 0 random obstacles.
  Infeasible by construction. Plus 40 circles hugging the start arm.'
expect: infeasible
robot:
  link_lengths: [0.43707, 0.416045, 0.374957, 0.410413, 0.340961, 0.341723, 0.36905, 0.489347, 0.407035, 0.413399]
obstacles:
- circle:
    center: [-0.26224, 0.000962]
    radius: 0.052448
- circle:
    center: [-0.201192, -0.168204]
    radius: 0.052448
- circle:
    center: [-0.239812, -0.160209]
    radius: 0.066902
- circle:
    center: [-0.230183, -0.008803]
    radius: 0.04039
- circle:
    center: [-0.105267, -0.153048]
    radius: 0.092784
- circle:
    center: [-0.243109, 0.015085]
    radius: 0.043307
- circle:
    center: [-0.593264, -0.425868]
    radius: 0.07504
- circle:
    center: [-0.713261, -0.29145]
    radius: 0.050166
- circle:
    center: [-0.528136, -0.321268]
    radius: 0.040843
- circle:
    center: [-0.577494, -0.161481]
    radius: 0.04982
- circle:
    center: [-0.660889, -0.553553]
    radius: 0.089626
- circle:
    center: [-0.921412, -0.52644]
    radius: 0.068946
- circle:
    center: [-0.829154, -0.684396]
    radius: 0.042088
- circle:
    center: [-1.015504, -0.627075]
    radius: 0.078164
- circle:
    center: [-1.112034, -0.865867]
    radius: 0.075191
- circle:
    center: [-1.093693, -0.628542]
    radius: 0.082359
- circle:
    center: [-1.189922, -0.856766]
    radius: 0.065949
- circle:
    center: [-1.121322, -0.630685]
    radius: 0.082652
- circle:
    center: [-1.408622, -0.989362]
    radius: 0.099326
- circle:
    center: [-1.577375, -0.814813]
    radius: 0.094358
- circle:
    center: [-1.450163, -0.981855]
    radius: 0.067754
- circle:
    center: [-1.605702, -0.866756]
    radius: 0.071469
- circle:
    center: [-1.785304, -1.140819]
    radius: 0.096337
- circle:
    center: [-1.723168, -0.915144]
    radius: 0.079232
- circle:
    center: [-1.83219, -1.143199]
    radius: 0.084369
- circle:
    center: [-1.727558, -0.91871]
    radius: 0.067094
- circle:
    center: [-1.948245, -1.147691]
    radius: 0.055523
- circle:
    center: [-2.130711, -1.113379]
    radius: 0.056863
- circle:
    center: [-2.072356, -1.36015]
    radius: 0.096397
- circle:
    center: [-2.103312, -1.071769]
    radius: 0.066023
- circle:
    center: [-2.261623, -1.531483]
    radius: 0.092029
- circle:
    center: [-2.622359, -1.520592]
    radius: 0.096309
- circle:
    center: [-2.320046, -1.526593]
    radius: 0.065895
- circle:
    center: [-2.507337, -1.407561]
    radius: 0.093231
- circle:
    center: [-2.90433, -1.688022]
    radius: 0.056999
- circle:
    center: [-2.746506, -1.531657]
    radius: 0.058632
- circle:
    center: [-2.863439, -1.718785]
    radius: 0.085772
- circle:
    center: [-2.755903, -1.493536]
    radius: 0.092542
- circle:
    center: [-3.186886, -1.605075]
    radius: 0.044565
- circle:
    center: [-3.08766, -1.447164]
    radius: 0.086401
- circle:
    center: [-3.139995, -1.623556]
    radius: 0.051599
- circle:
    center: [-3.198291, -1.424576]
    radius: 0.056866
start: [-2.8593, 0.506787, 0.134387, -0.730731, 0.451106, -0.528901, 0.708556, -0.109136, -0.777525, -0.300153]
goal: [3.715465, 1.340827]
goal_tolerance: 0.02
