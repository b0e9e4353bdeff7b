"""fibration_ros: a motion planner for planar n-R arms, as a library and a ROS 2 node.

Layers, each importing only those after it: ``tools`` -> ``ros`` -> ``planner`` -> ``search`` ->
``stages`` -> ``core``.
"""
import sys as _sys

from fibration_ros.core import scene as _scene

# ``from fibration_ros.scene import load_scenario`` is the public path of the scenario loader; the
# module lives in the core. An alias, not a file, so that the module has one place.
_sys.modules[__name__ + ".scene"] = _scene
scene = _scene
