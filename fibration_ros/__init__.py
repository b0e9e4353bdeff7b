"""fibration_ros: a motion planner for planar n-R arms, as a library and a ROS 2 node.

Layers, each importing only those after it: ``tools`` -> ``ros`` -> ``planner`` -> ``search`` ->
``stages`` -> ``core``.
"""
import sys as _sys

from fibration_ros.core import scenario_file as _scenario_file

# ``from fibration_ros.scene import Query, load_scenario`` is the public path of the scenario
# loader and the types it reads into: the scenario file module of the core, which names them.
# An alias, not a file, so that the module has one place.
_sys.modules[__name__ + ".scene"] = _scenario_file
scene = _scenario_file
