name: huge_image
description: 'A map image whose header claims 100000 x 100000 pixels (1e10 cells): refused with a clear error,
  before any pixel is decoded. It raised PIL.Image.DecompressionBombError out of load_scenario (a
  traceback from fibration-plan); an image of 12000 x 12000 pixels was read whole (1.3 GB).'
robot:
  link_lengths: [1.0, 0.8]
  link_radius: 0.02
start: [0.0, 0.5]
goal: [1.5, 0.5]
occupancy:
  map: huge_image_map.yaml
