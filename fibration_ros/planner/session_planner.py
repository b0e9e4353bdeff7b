"""The planner of a planning session: per arm, resolution and grid, updated where only the
obstacles or the grid's cells changed (``SessionPlanner``)."""
from __future__ import annotations

import time

from fibration_ros.core.grid_tiles import GridObstacles
from fibration_ros.core.resolution import Resolution
from fibration_ros.core.scene import Scene
from fibration_ros.planner.fibration_planner import FibrationPlanner
from fibration_ros.planner.plan_request import GridInput
from fibration_ros.planner.unknown_space import UnknownSpacePlanner, trajectory_scene


class SessionPlanner:
    """A ``FibrationPlanner`` for a scene, or an ``UnknownSpacePlanner`` for a scene and a grid,
    and the grid's obstacles: a new grid of the same size and place keeps the polygons of every
    tile no changed cell touches (``core/grid_tiles``), and the planners their stages where the
    change does not reach."""

    def __init__(self):
        self._planner: FibrationPlanner | UnknownSpacePlanner | None = None
        self._planned_for: tuple | None = None   # (scene, resolution, grid) of the planner
        self._grid: tuple[GridInput, float, GridObstacles] | None = None   # the latest grid's obstacles

    def grid_obstacles(self, occupancy: GridInput, arm) -> GridObstacles:
        """The obstacles of a grid's cells for the arm, from those of the grid before."""
        reach = arm.total_length + arm.link_radius
        if self._grid is not None and self._grid[:2] == (occupancy, reach):
            return self._grid[2]
        previous = self._grid[2] if self._grid is not None and self._grid[1] == reach else None
        built = GridObstacles(occupancy.cells(), reach, previous=previous)
        self._grid = (occupancy, reach, built)
        return built

    def trajectory_scene(self, scene: Scene, occupancy: GridInput | None) -> Scene:
        """What a trajectory answered among ``scene`` and ``occupancy`` was verified against, and
        must stay clear of to be kept (the scene itself without a grid)."""
        if occupancy is None:
            return scene
        return trajectory_scene(scene, self.grid_obstacles(occupancy, scene.arm), occupancy.unknown_space)

    def planner(self, scene: Scene, resolution: Resolution, occupancy: GridInput | None = None,
                timings: dict | None = None, defer_stages: bool = False):
        """The planner for ``scene`` (and ``occupancy``) at ``resolution``: the session's, its
        obstacles and cells updated where only they changed, else a new one."""
        key = (scene, resolution, occupancy)
        if self._planned_for == key:
            return self._planner
        began = time.perf_counter()
        planner, before = self._planner, self._planned_for
        same_arm = before is not None and before[0].arm == scene.arm and before[1] == resolution
        if occupancy is None and same_arm and before[2] is None:
            # a SceneError leaves the planner on its old set, and the key with it
            planner.update_obstacles(scene.obstacles, defer_stages=defer_stages)
        elif occupancy is None:
            planner = FibrationPlanner(scene, resolution)
        elif same_arm and before[2] is not None:
            planner.update(obstacles=scene.obstacles, model=occupancy.unknown_space,
                           grid_obstacles=self.grid_obstacles(occupancy, scene.arm))
        else:
            planner = UnknownSpacePlanner(scene, None, occupancy.unknown_space, resolution,
                                          grid_obstacles=self.grid_obstacles(occupancy, scene.arm))
        if timings is not None and planner is self._planner:
            timings["update_obstacles"] = time.perf_counter() - began
        self._planner, self._planned_for = planner, key
        return planner

    def first_planner(self, scene: Scene, resolution: Resolution, occupancy: GridInput | None = None
                      ) -> FibrationPlanner:
        """The FibrationPlanner whose stages a plan builds first (the free model's among a grid,
        unless the model is obstacle): its stages are the ones the markers draw."""
        planner = self.planner(scene, resolution, occupancy)
        return planner if occupancy is None else planner.first_planner()
