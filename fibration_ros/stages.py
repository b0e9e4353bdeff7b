"""The stage workspaces R_1R .. R_nR of one scene, built lazily and cached.

``StageCache`` holds what each stage depends on: the base occupancy on the scene and the base
grid, and one ``StageChain`` per resolution and start component, so moving the start within its
component or changing the goal reuses them. A chain lifts one link at a time, only as far as a
query asks, so a query can stop as soon as a stage proves it infeasible.
"""
from __future__ import annotations

import time

from .base_stage import BaseOccupancy, BaseStage, build_base_stage, build_occupancy
from .fiber_lift import lift
from .scene import Scene
from .workspace import Lattice, StageWorkspace


class StageChain:
    """R_1R .. R_nR for one start component, built lazily so a query can stop early."""

    def __init__(self, scene: Scene, base: BaseStage, samples: int, base_seconds: float):
        self.scene, self.samples = scene, samples
        self.stages: list[StageWorkspace] = [base.r1, base.r2]
        self.build_seconds = base_seconds   # what building these stages has cost so far

    @property
    def built(self) -> int:
        """How many stages exist already (R_1R .. R_builtR)."""
        return len(self.stages)

    def get(self, m: int, work: dict) -> StageWorkspace:
        """Stage m, lifting as far as needed; the lifts' times and link checks go into ``work``."""
        while len(self.stages) < m:
            began = time.perf_counter()
            stage, stats = lift(self.scene, self.stages[-1], self.samples)
            seconds = time.perf_counter() - began
            work["time_s"][f"lift_{stage.stage}"] = seconds
            self.build_seconds += seconds
            work["stage_link_checks"] += stats.link_checks
            self.stages.append(stage)
        return self.stages[m - 1]


class StageCache:
    """Base occupancies per grid and stage chains per (resolution, start component)."""

    def __init__(self, scene: Scene):
        self.scene = scene
        self.occupancy: dict[int, BaseOccupancy] = {}
        self.chains: dict[tuple, StageChain] = {}

    def lattice(self, resolution) -> Lattice:
        return Lattice(resolution.lattice_cell, self.scene.arm.total_length + 2 * resolution.lattice_cell)

    def chain(self, resolution, start, work: dict) -> StageChain | None:
        """The chain of the start's base component; None when the start's base cell is blocked."""
        began = time.perf_counter()
        occupancy = self.occupancy.get(resolution.base_grid)
        if occupancy is None:
            occupancy = self.occupancy[resolution.base_grid] = build_occupancy(self.scene, resolution.base_grid)
            work["stage_link_checks"] += occupancy.link_checks
        cell = occupancy.cell_of(start[0], start[1])
        component = int(occupancy.components[cell])
        key = (resolution, component)
        chain = self.chains.get(key)
        if chain is None and component:
            base = build_base_stage(self.scene, occupancy, cell, self.lattice(resolution))
            seconds = time.perf_counter() - began
            chain = self.chains[key] = StageChain(self.scene, base, resolution.fiber_samples, seconds)
            work["time_s"]["base_stage"] = seconds
        return chain
