image: occupancy_walled_map.pgm
mode: trinary
resolution: 0.1
origin: [3.5229532509130825, 1.807982409173537, 2.8303468781729233]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
