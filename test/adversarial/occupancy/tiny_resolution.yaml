name: tiny_resolution
description: 'A 2 x 2 grid of 1e-200 m cells beside the arm: refused with a clear error (no sensor maps in cells
  below a micrometre: a unit error). It raised shapely GEOSException (TopologyException) out of plan():
  the reach in cell units, 1e200, overflows the geometry.'
robot:
  link_lengths: [0.6, 0.5]
  link_radius: 0.01
start: [0.3, 0.4]
goal: [0.2, 0.9]
goal_tolerance: 0.03
occupancy:
  resolution: 1.0e-200
  origin: [0.1, 0.1, 0.0]
  width: 2
  height: 2
  data: [100, 100, 100, 100]
