"""The planner: ``FibrationPlanner`` and the query run, and the planning session a caller keeps
across its requests (``session.PlanningSession``, served in ``planning_process``). Imports the
search, the stages and the core.

``from fibration_ros.planner import FibrationPlanner, Resolution, forget_shared_caches`` is the
public import path and stays."""
from fibration_ros.core.resolution import Resolution
from fibration_ros.planner.fibration_planner import (FibrationPlanner, forget_shared_caches, prepare_search,
                                                     search_preparation)

__all__ = ["FibrationPlanner", "Resolution", "forget_shared_caches", "prepare_search", "search_preparation"]
