"""The stage workspaces R_1R .. R_nR of one scene, built lazily and cached.

Each lift keeps only the start's component (fiber_lift), so stage m+1 depends on which component
of R_mR x S^1 the start lies in, not only on its base component. ``StageCache`` holds the base
occupancy per grid and, per resolution and base component, a tree of lifted stages: the children
of a stage are its lifts for the different start components met so far. A start reuses a cached
lift exactly when its own pair (cell of the tip of link m, bin of link m+1) lies in that lift's
component -- components are disjoint, so that pair names the component. Moving the start within
its components or changing the goal therefore reuses every stage; a start in another component
at stage m shares stages 1..m and lifts the rest.

``StageChain`` is one start's path through that tree, lifting one link at a time only as far as
a query asks, so a query can stop as soon as a stage proves it infeasible. Refining a chain where
it leaves the answer undecided is ``stages/refinement``'s.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from fibration_ros.stages.base_stage import (BaseOccupancy, ComponentSamples, build_base_stage, build_occupancy, component_samples,
                         link1_arc)
from fibration_ros.stages.fiber_lift import lift, orientation_bin
from fibration_ros.core.kinematics import absolute_angles, joint_positions
from fibration_ros.stages.incremental import BlockedRows, bounding_disk, obstacle_changes
from fibration_ros.core.scene import Circle, Scene, SceneError
from fibration_ros.core.termination import Terminated, TerminationCondition, never
from fibration_ros.stages.workspace import Lattice, StageWorkspace, covering_cell


# a stage's nominal cost (s, see core/work_clock), about its wall time on the reference machine
# (docs/performance.md: the work clock): a lift's fixed part and its part per (pivot cell,
# orientation) pair; the base stage's per cell of its torus grid. Nominal, not measured: a plan
# schedules the same whether its stages were built just now, cached, or rebuilt after an
# obstacle change.
LIFT_SECONDS = 3e-3
LIFT_PAIR_SECONDS = 5e-8
BASE_CELL_SECONDS = 2.5e-7
# an obstacle change of more obstacles than this (or than half the new set), or of obstacles of
# more vertices than INCREMENTAL_VERTICES (a circle counts one), starts the cache again instead
# of updating it row by row: each changed obstacle costs its own pass over the rows, paid before
# the next plan and outside its deadline, where a fresh build is paid within it
INCREMENTAL_CHANGES = 64
# two outlines of the node's default max_polygon_points: one such outline moved stays an update
INCREMENTAL_VERTICES = 8192


def _vertex_count(obstacle) -> int:
    if isinstance(obstacle, Circle):
        return 1
    return len(obstacle.shell) + sum(len(hole) for hole in obstacle.holes)


def base_stage_seconds(grid: int) -> float:
    """The base stage's nominal cost on a ``grid`` x ``grid`` torus (see LIFT_SECONDS)."""
    return BASE_CELL_SECONDS * grid ** 2


@dataclass
class _Node:
    """One stage workspace, the wall seconds building it took, and its lifts for the start
    components seen."""

    stage: StageWorkspace
    seconds: float = 0.0
    lifts: list["_Node"] = field(default_factory=list)


class StageChain:
    """R_1R .. R_nR for one start, built lazily so a query can stop early."""

    def __init__(self, scene: Scene, r1: StageWorkspace, base: _Node, samples: int, start, caches: dict,
                 base_grid: int):
        self.scene, self.samples, self._caches, self.base_grid = scene, samples, caches, base_grid
        self._r1 = r1
        self._path = [base]   # the base node (R_2R), then one lifted node per stage
        start = self._start = np.asarray(start, dtype=float)
        self._tips = joint_positions(scene.arm.link_lengths, start)   # tip of link m at index m
        self._orientations = absolute_angles(start)                 # link k+1 at index k
        self._follow_cached()

    def _start_pair(self, stage: StageWorkspace) -> tuple[tuple[int, int], int]:
        """The start's (cell of the tip of link m, bin of link m+1) for the lift of stage m."""
        row, col = stage.lattice.index(self._tips[stage.stage])
        return (int(row), int(col)), orientation_bin(float(self._orientations[stage.stage]), self.samples)

    def _follow_cached(self) -> None:
        """Walk down the lifts already built whose component holds the start."""
        while len(self._path) + 1 < self.scene.arm.n:
            node = self._path[-1]
            cell, bin_ = self._start_pair(node.stage)
            child = next((c for c in node.lifts if c.stage.fiber_component_holds(cell, bin_)), None)
            if child is None:
                return
            self._path.append(child)

    @property
    def stages(self) -> list[StageWorkspace]:
        self._follow_cached()   # another chain may have lifted further in the meantime
        return [self._r1] + [node.stage for node in self._path]

    @property
    def built(self) -> int:
        """How many stages exist already (R_1R .. R_builtR)."""
        return len(self.stages)

    @property
    def build_seconds(self) -> float:
        """The nominal cost of the stages built (cached ones included: the cost of the level)."""
        return sum(self.stage_seconds(m) for m in range(2, self.built + 1))

    def measured_seconds(self, m: int) -> float:
        """What building stage m (>= 2) took on the wall when it was built (0 when not built):
        the wall-side estimate of the next lift, never the schedule's (see stage_seconds)."""
        self._follow_cached()
        return self._path[m - 2].seconds if 2 <= m < len(self._path) + 2 else 0.0

    def stage_seconds(self, m: int) -> float:
        """Stage m's nominal cost (see LIFT_SECONDS), known before it is built: the base stage's
        (m = 2), or the lift of R_(m-1)R once that is built (else 0)."""
        if m == 2:
            return base_stage_seconds(self.base_grid)
        stages = self.stages
        if 3 <= m <= len(stages) + 1:
            return LIFT_SECONDS + LIFT_PAIR_SECONDS * stages[m - 2].cell_count * self.samples
        return 0.0

    def start_point(self, m: int) -> tuple[np.ndarray, float]:
        """The start's (tip of link m, absolute orientation of link m+1): the point of the
        product R_mR x S^1 the start lies at."""
        return self._tips[m], float(self._orientations[m])

    @property
    def start_configuration(self) -> np.ndarray:
        return self._start

    @property
    def lattice(self):
        return self._path[0].stage.lattice

    def get(self, m: int, work: dict, stop: TerminationCondition = never) -> StageWorkspace:
        """Stage m, lifting as far as needed; the lifts' times and link checks go into ``work``.
        ``stop``: the lifts' termination condition (core/termination); a lift it cuts short
        raises Terminated and is not kept."""
        while self.built < m:
            node = self._path[-1]
            began = time.perf_counter()
            stage, stats = lift(self.scene, node.stage, self.samples, self._start_pair(node.stage), self._caches,
                                stop=stop)
            seconds = time.perf_counter() - began
            work["time_s"][f"lift_{stage.stage}"] = seconds
            work["stage_link_checks"] += stats.link_checks
            child = _Node(stage, seconds)
            if stage.has_fiber_component:   # an uncertain lift names no component to reuse
                node.lifts.append(child)
            self._path.append(child)
        return self.stages[m - 1]


class StageCache:
    """Base occupancies per grid and trees of stages per (resolution, start base component), and
    the blocked fibers per pivot they are built from (``blocked``, kept across obstacle changes)."""

    def __init__(self, scene: Scene):
        self.scene = scene
        self.occupancy: dict[int, BaseOccupancy] = {}
        self.bases: dict[tuple, tuple[StageWorkspace, _Node]] = {}
        self.blocked: dict[tuple, BlockedRows] = {}

    def update_obstacles(self, scene: Scene) -> dict:
        """Move to ``scene`` (same arm, other obstacles). The blocked rows within reach of a changed
        obstacle are updated; a stage is kept when no changed obstacle can reach it (its link from
        any of its pivots, or its cells through the clip) and the stage it lifts is kept, the
        rest is dropped and lifted again from the rows on the next query. Returns what the
        change touched."""
        if scene.arm != self.scene.arm:
            raise SceneError("update_obstacles keeps the arm: make a new planner for another arm")
        added, removed = obstacle_changes(self.scene.obstacles, scene.obstacles)
        vertices = sum(_vertex_count(o) for o in added + removed)
        if len(added) + len(removed) > max(INCREMENTAL_CHANGES, len(scene.obstacles) // 2) \
                or vertices > INCREMENTAL_VERTICES:
            return self._start_again(scene, added, removed)
        touched = sum(rows.update(added, removed) for rows in self.blocked.values())
        self.scene = scene
        disks = [bounding_disk(o) for o in added + removed]
        kept = {"bases_kept": 0, "stages_kept": 0, "stages_dropped": 0}
        for grid, occupancy in list(self.occupancy.items()):
            rebuilt = build_occupancy(scene, grid, self.blocked)   # from the updated rows: cheap
            same = np.array_equal(rebuilt.free, occupancy.free)
            for key in [key for key in self.bases if key[0].base_grid == grid]:
                r1, root = self.bases[key]
                if same and not self._base_reached(disks, root.stage.lattice, grid):
                    kept["bases_kept"] += 1
                    self._prune(root, disks, kept)
                else:
                    del self.bases[key]
                    kept["stages_dropped"] += 1 + self._count(root)
            if not same:
                self.occupancy[grid] = rebuilt   # the same grid: labels (and so the keys) are kept
        return {"added": len(added), "removed": len(removed), "rows_touched": touched, **kept}

    def _start_again(self, scene: Scene, added: list, removed: list) -> dict:
        """Forget every stage and row: the next query builds them for ``scene``, within its
        deadline, as a fresh cache would (a change of thousands of obstacles, updated row by
        row, took seconds that no plan's deadline bounded)."""
        dropped = sum(1 + self._count(root) for _, root in self.bases.values())
        self.scene = scene
        self.occupancy.clear()
        self.bases.clear()
        self.blocked.clear()
        return {"added": len(added), "removed": len(removed), "rows_touched": 0, "bases_kept": 0,
                "stages_kept": 0, "stages_dropped": dropped, "started_again": True}

    def _base_reached(self, disks, lattice: Lattice, grid: int) -> bool:
        """Can a changed obstacle (grown by the link radius, as the clip grows it) meet a cell R_1R
        or R_2R may mark before their clip? Those cells' centres lie within l1 + l2 + the tips'
        uncertainty h (l1 + 2 l2) + (1/sqrt2 + sqrt2) cells of the base (``build_base_stage``'s
        marks); 2 h (l1 + l2) + 3 cells bounds that from above."""
        arm = self.scene.arm
        reach = sum(arm.link_lengths[:2]) * (1 + 2 * math.pi / grid) + 3 * lattice.cell
        return any(float(np.linalg.norm(centre)) - radius - arm.link_radius <= reach for centre, radius in disks)

    def _prune(self, node: _Node, disks, kept: dict) -> None:
        """Keep the lifts of ``node`` no changed obstacle can reach, recursively; drop the rest.

        A lift of stage m depends on the obstacles through link m+1's rows at stage m's pivots
        (an obstacle matters within the link's length of a pivot) and through the clip of its
        cells, whose centres lie within length + uncertainty + 3 cells of a pivot: an obstacle
        (grown by the link radius) beyond that from every pivot leaves the lift as it was."""
        if not node.lifts:
            return
        arm = self.scene.arm
        stage = node.stage
        length = arm.link_lengths[stage.stage]
        cell = stage.lattice.cell
        samples = node.lifts[0].stage.fiber_samples or 1
        reach = length + cell / math.sqrt(2.0) + length * math.pi / samples + 3 * cell + arm.link_radius
        pivots = stage.centers
        reached = len(pivots) > 0 and any(
            float(np.linalg.norm(pivots - centre, axis=1).min()) - radius <= reach for centre, radius in disks)
        if reached:
            kept["stages_dropped"] += self._count(node)
            node.lifts.clear()
            return
        for child in node.lifts:
            kept["stages_kept"] += 1
            self._prune(child, disks, kept)

    @staticmethod
    def _count(node: _Node) -> int:
        """How many lifts hang below ``node``."""
        return sum(1 + StageCache._count(child) for child in node.lifts)

    def lattice(self, resolution) -> Lattice:
        cell = covering_cell(self.scene.arm.total_length, resolution.lattice_cell)
        return Lattice(cell, self.scene.arm.total_length + 2 * cell)

    def base_occupancy(self, grid: int, work: dict, stop: TerminationCondition = never) -> BaseOccupancy:
        """The base grid's occupancy (built on first use; its link checks go into ``work``;
        ``stop`` as in ``StageChain.get``: one cut short is not kept)."""
        occupancy = self.occupancy.get(grid)
        if occupancy is None:
            occupancy = self.occupancy[grid] = build_occupancy(self.scene, grid, self.blocked, stop)
            work["stage_link_checks"] += occupancy.link_checks
        return occupancy

    def link1_arc(self, grid: int, q1: float) -> np.ndarray | None:
        """The q1 centres of the start's arc of link 1 alone (base_stage.link1_arc), from the
        row the occupancy of ``grid`` is built from (so it costs nothing twice)."""
        return link1_arc(self.scene, grid, q1, self.blocked)

    def base_samples(self, grid: int, start, work: dict, stop: TerminationCondition = never) -> ComponentSamples | None:
        """The start's base component as disks (no workspace lattice); None when its cell is blocked."""
        occupancy = self.base_occupancy(grid, work, stop)
        return component_samples(self.scene, occupancy, occupancy.cell_of(start[0], start[1]))

    def chain(self, resolution, start, work: dict, stop: TerminationCondition = never) -> StageChain | None:
        """The chain of the start's components; None when the start's base cell is blocked.
        ``stop`` as in ``StageChain.get``: a base stage cut short is not kept."""
        began = time.perf_counter()
        occupancy = self.base_occupancy(resolution.base_grid, work, stop)
        cell = occupancy.cell_of(start[0], start[1])
        component = int(occupancy.components[cell])
        if not component:
            return None
        key = (resolution, component)
        if key not in self.bases:
            base = self._base(occupancy, cell, resolution, stop)
            seconds = time.perf_counter() - began
            self.bases[key] = (base.r1, _Node(base.r2, seconds))
            work["time_s"]["base_stage"] = seconds
        r1, root = self.bases[key]
        return StageChain(self.scene, r1, root, resolution.fiber_samples, start, self.blocked,
                          resolution.base_grid)

    def _base(self, occupancy: BaseOccupancy, cell, resolution, stop: TerminationCondition = never):
        if stop():
            raise Terminated("stopped before the base stage's workspaces")
        base = build_base_stage(self.scene, occupancy, cell, self.lattice(resolution))
        base.r2.evidence = {"components": int(np.count_nonzero(np.unique(occupancy.components))),
                            "component_cells": base.cell_count, "base_grid": occupancy.grid}
        return base
