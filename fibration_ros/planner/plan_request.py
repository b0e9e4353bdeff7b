"""What one plan of a planning session is asked for (``PlanRequest``): the scene, the planner's
resolution, the query, the timing limits, the seed and the budget."""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

from fibration_ros.core.resolution import Resolution
from fibration_ros.core.scene import Query, Scene
from fibration_ros.planner.deadline import Budget


@dataclass(frozen=True)
class PlanRequest:
    """Two requests that compare equal are planned identically (the budget aside: the same
    inputs get the same schedule whatever a caller waited for), so they share one answer."""

    scene: Scene
    resolution: Resolution
    query: Query
    max_joint_velocity: tuple[float, ...] | float
    max_joint_acceleration: float | None = None
    seed: int = 0
    max_joint_jerk: tuple[float, ...] | float | None = None   # None: no jerk limit
    budget: Budget = field(default_factory=lambda: Budget.starting_now(2.0), compare=False)

    def aims_as(self, other: "PlanRequest | None") -> bool:
        """The same goal, resolution, limits and seed (the start and the obstacles aside): a
        trajectory planned for ``other`` serves this request's arm as well, wherever it is on it."""
        return other is not None and dataclasses.replace(other, scene=self.scene, query=dataclasses.replace(
            other.query, start=self.query.start)) == self
