name: not_utf8
description: 'A map YAML that is not UTF-8 text: refused with a clear error. It raised UnicodeDecodeError out of
  load_scenario (a traceback from fibration-plan).'
robot:
  link_lengths: [1.0, 0.8]
start: [0.0, 0.5]
goal: [1.5, 0.5]
occupancy:
  map: not_utf8_map.yaml
