"""What one plan of a planning session is asked for (``PlanRequest``): the scene, the occupancy
grid beside it (``GridInput``), the planner's resolution, the query, the timing limits, the seed
and the budget."""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

from fibration_ros.core.occupancy_grid import (DEFAULT_FREE_THRESHOLD, DEFAULT_OCCUPIED_THRESHOLD, GridCells,
                                               OccupancyGrid, UnknownSpace, classify)
from fibration_ros.core.resolution import Resolution
from fibration_ros.core.scene import Query, Scene
from fibration_ros.planner.deadline import Budget


@dataclass(frozen=True)
class GridInput:
    """An occupancy grid as a plan is asked to take it: the grid, the thresholds that classify
    its cells and the model of its unknown space. Two equal ones are the same cells, planned
    alike."""

    grid: OccupancyGrid
    occupied_threshold: int = DEFAULT_OCCUPIED_THRESHOLD
    free_threshold: int = DEFAULT_FREE_THRESHOLD
    unknown_space: UnknownSpace = UnknownSpace.TWO_SIDED

    def cells(self) -> GridCells:
        return classify(self.grid, self.occupied_threshold, self.free_threshold)


@dataclass(frozen=True)
class PlanRequest:
    """Two requests that compare equal are planned identically (the budget aside: the same
    inputs get the same schedule whatever a caller waited for), so they share one answer.
    ``occupancy``: the grid planned among beside the scene's obstacles (None: none)."""

    scene: Scene
    resolution: Resolution
    query: Query
    max_joint_velocity: tuple[float, ...] | float
    max_joint_acceleration: float | None = None
    seed: int = 0
    max_joint_jerk: tuple[float, ...] | float | None = None   # None: no jerk limit
    budget: Budget = field(default_factory=lambda: Budget.starting_now(2.0), compare=False)
    occupancy: GridInput | None = None

    def aims_as(self, other: "PlanRequest | None") -> bool:
        """The same goal, resolution, limits and seed (the start, the obstacles and the grid
        aside): a trajectory planned for ``other`` serves this request's arm as well, wherever
        it is on it, as long as it is clear of this request's obstacles and cells."""
        return other is not None and dataclasses.replace(other, scene=self.scene, occupancy=self.occupancy,
                                                         query=dataclasses.replace(other.query,
                                                                                   start=self.query.start)) == self
