image: occupancy_clear_map.pgm
mode: trinary
resolution: 0.1
origin: [-2.59379462599881, -2.9920276466202136, 0.07117311340949772]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
