name: large_image
description: 'A map image of 9000 x 8000 pixels (72e6 cells, below Pillow''s own limit): refused from its
  header, before any pixel is decoded. An image of 12000 x 12000 pixels was read whole (1.3 GB of memory),
  and an 8192 x 8192 one took 7 s to plan on a 2 s budget.'
robot:
  link_lengths: [1.0, 0.8]
  link_radius: 0.02
start: [0.0, 0.5]
goal: [1.5, 0.5]
occupancy:
  map: large_image_map.yaml
