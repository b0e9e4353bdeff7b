"""The resolution of a plan: grid, lattice and sample counts of the stages and the search."""
from __future__ import annotations

import math
from dataclasses import dataclass

from fibration_ros.core.scene import SceneError

RESOLUTION_LIMITS = {
    "base_grid": (32, 2048),
    "lattice_cell": (0.005, 0.5),
    "fiber_samples": (16, 1024),
    "search_step": (0.005, 0.5),
    "orientation_bins": (16, 1024),
}


@dataclass(frozen=True)
class Resolution:
    """How finely a plan looks: the base grid, the stage lattice, the fiber samples, the
    search's pivot lattice and orientation bins. Construction refuses (SceneError) any value
    outside RESOLUTION_LIMITS."""

    base_grid: int = 256          # N x N cells over (q1, q2)
    lattice_cell: float = 0.04    # m, workspace lattice of the stage sets
    fiber_samples: int = 64       # orientations per S^1 fiber in the lifts
    search_step: float = 0.1      # m, pivot lattice of the reduced-space search
    orientation_bins: int = 64    # fiber bins of the last link in the search

    def __post_init__(self) -> None:
        for name, (low, high) in RESOLUTION_LIMITS.items():
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and low <= value <= high):
                raise SceneError(f"resolution {name} must be in [{low}, {high}], got {value!r}")

    def refined(self) -> "Resolution":
        """Twice as fine everywhere, clamped to the limits."""
        def clamp(name, value):
            low, high = RESOLUTION_LIMITS[name]
            return type(getattr(self, name))(min(high, max(low, value)))
        return Resolution(clamp("base_grid", self.base_grid * 2),
                          clamp("lattice_cell", self.lattice_cell / 2),
                          clamp("fiber_samples", self.fiber_samples * 2),
                          clamp("search_step", self.search_step / 2),
                          clamp("orientation_bins", self.orientation_bins * 2))
