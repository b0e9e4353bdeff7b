"""The planner: scene -> base stage -> fiber lifts -> search -> lift -> verify -> result.

``FibrationPlanner`` holds one scene and caches what each stage depends on: the base occupancy
on the scene and grid, the stage workspaces on the start's base component, so moving the start
within its component or changing the goal reuses them. A query that neither finds a verified
trajectory nor proves infeasibility is retried at finer resolutions until its time budget is
spent, then answered ``unknown`` with what was tried.
"""
from __future__ import annotations

import math
import threading
import time
from dataclasses import asdict, dataclass

import numpy as np

from . import certificates
from .lift import densify
from .result import Certificate, PlanResult, Reason, Status, Trajectory
from .scene import Query, Scene, SceneError
from .kinematics import tip_position
from .repair import JointSpaceRepair
from .search import ReducedSpaceSearch, SearchSettings, goal_configurations
from .geometry import wrap_angle
from .verify import ArmChecker, verify_trajectory
from .stages import StageCache
from .workspace import StageWorkspace

# the search certifies motions with clearance lower bounds beyond this distance (m)
SEARCH_EXACT_WITHIN = 0.3
# the reduced-space A* gets this share of the remaining time (at most SEARCH_SECONDS) before the
# joint-space repair takes over (0.03 s instead of 0.1 s: paper_5r warm 0.15 -> 0.09 s, corridor
# 0.19 -> 0.13 s cold, and no benchmark scene lost its answer)
SEARCH_SHARE = 0.3
SEARCH_SECONDS = 0.03
# a refined level halves the lattice cell and doubles the grid and fiber: about 8x the stage work
REFINEMENT_COST = 8.0
GOAL_CONFIGURATIONS = 16
GOAL_HINT_CELLS = 64

RESOLUTION_LIMITS = {
    "base_grid": (32, 2048),
    "lattice_cell": (0.005, 0.5),
    "fiber_samples": (16, 1024),
    "search_step": (0.005, 0.5),
    "orientation_bins": (16, 1024),
}


@dataclass(frozen=True)
class Resolution:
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


class FibrationPlanner:
    def __init__(self, scene: Scene, resolution: Resolution = Resolution(), max_refinements: int = 2,
                 safety_margin: float = 0.002):
        self.scene = scene
        self.resolution = resolution
        self.max_refinements = max_refinements
        # searched motions keep this distance (m) from obstacles where the start allows it
        self.safety_margin = safety_margin
        self.validity = ArmChecker(scene)
        self._search_checkers: dict[float, ArmChecker] = {}
        self._lock = threading.Lock()
        self.stages = StageCache(scene)

    # ---- stage workspaces -------------------------------------------------------------------
    def stage_workspaces(self, start, resolution: Resolution | None = None) -> list[StageWorkspace]:
        """R_1R .. R_nR for the start's base component (for plots and diagnostics)."""
        work = {"time_s": {}, "stage_link_checks": 0}
        with self._lock:
            chain = self.stages.chain(resolution or self.resolution, start, work)
            if chain is None:
                return []
            return [chain.get(m, work) for m in range(1, self.scene.arm.n + 1)]

    @property
    def link_checks(self) -> int:
        return self.validity.link_checks + sum(c.link_checks for c in self._search_checkers.values())

    def _search_checker(self, start_clearance: float) -> ArmChecker:
        """A start closer than the margin still gets a plan: the margin shrinks to fit it (in
        0.1 mm steps, so the cache of checkers stays small however many queries come)."""
        if not math.isfinite(start_clearance):   # no obstacle at all
            return self._search_checkers.setdefault(self.safety_margin, ArmChecker(self.scene, self.safety_margin))
        margin = min(self.safety_margin, math.floor(0.5 * start_clearance / 1e-4) * 1e-4)
        if margin not in self._search_checkers:
            self._search_checkers[margin] = ArmChecker(self.scene, margin, exact_within=SEARCH_EXACT_WITHIN)
        return self._search_checkers[margin]

    # ---- planning ---------------------------------------------------------------------------
    def plan(self, query: Query, time_budget: float = 2.0, max_joint_velocity=1.0,
             max_joint_step: float = 0.05, max_joint_acceleration=None) -> PlanResult:
        """``max_joint_velocity`` / ``max_joint_acceleration``: a scalar or one value per joint."""
        query.check_against(self.scene.arm)
        limits = (max_joint_velocity,) + (() if max_joint_acceleration is None else (max_joint_acceleration,))
        if not (all(np.all(np.asarray(v, dtype=float) > 0) for v in limits) and max_joint_step > 0
                and time_budget > 0):
            raise SceneError("time_budget, max_joint_velocity, max_joint_acceleration and max_joint_step "
                             "must be positive")
        timing = (max_joint_velocity, max_joint_acceleration)
        with self._lock:
            return self._plan(query, time_budget, timing, max_joint_step)

    def _plan(self, query: Query, time_budget, timing, max_joint_step) -> PlanResult:
        began = time.perf_counter()
        deadline = time.monotonic() + time_budget
        timings: dict[str, float] = {}
        checks_before = self.link_checks
        names = self.scene.arm.joint_names
        stats: dict = {"time_s": timings, "stage_link_checks": 0, "resolution": asdict(self.resolution)}

        def finish(result: PlanResult) -> PlanResult:
            timings["total"] = time.perf_counter() - began
            stats["collision_checks"] = stats["stage_link_checks"] + self.link_checks - checks_before
            n, samples = self.scene.arm.n, self.resolution.fiber_samples
            stats["full_grid_link_checks"] = n * float(samples) ** n
            result.stats = stats
            return result

        def infeasible(certificate: Certificate) -> PlanResult:
            return finish(PlanResult(Status.INFEASIBLE, names, certificate=certificate,
                                     message=f"infeasible: {certificate.explanation} "
                                             f"[stage {certificate.stage}, {certificate.reason.value}]"))

        start = np.asarray(query.start, dtype=float)
        start_clearance = self.validity.link_clearances(start)[0]
        certificate = certificates.check_reach(self.scene, query)
        certificate = certificate or certificates.check_start(self.scene, start_clearance)
        certificate = certificate or certificates.check_goal_region(self.scene, query)
        timings["trivial_checks"] = time.perf_counter() - began
        if certificate:
            return infeasible(certificate)

        tried = []
        resolution = self.resolution
        for attempt in range(self.max_refinements + 1):
            stage_began = time.perf_counter()
            chain = self.stages.chain(resolution, start, stats)
            if chain is None:
                # the exact check said the start is free, yet its whole cell counts as blocked:
                # only possible through rounding, so claim nothing
                tried.append({**asdict(resolution), "outcome": "start cell blocked"})
                break
            out_of_time = False
            for m in range(1, self.scene.arm.n + 1):
                # a lift is the unit of stage work that can be skipped when the budget is gone
                if len(chain.stages) < m and time.monotonic() > deadline:
                    out_of_time = True
                    break
                certificate = certificates.check_stage(self.scene, query, chain.get(m, stats), asdict(resolution))
                if certificate:
                    break
            stats["stage_cells"] = [stage.cell_count for stage in chain.stages]
            timings["stages"] = timings.get("stages", 0.0) + time.perf_counter() - stage_began
            if certificate:
                return infeasible(certificate)
            if out_of_time:
                tried.append({**asdict(resolution), "outcome": f"time ran out after building R_1R.."
                                                               f"R_{len(chain.stages)}R of R_{self.scene.arm.n}R"})
                break

            # A finer level can only help a proof where the goal is reached through the sets'
            # margins alone: when a stage sample (representative) comes near the goal, the search
            # gets all the time. Otherwise, when the finer stages (about REFINEMENT_COST times
            # this level's) fit in half the remaining time, it gets a third and leaves the rest.
            tips = chain.get(self.scene.arm.n, stats)
            hints = self._goal_hints(tips, query)
            remaining = deadline - time.monotonic()
            refine = (attempt < self.max_refinements and not self._goal_sampled(hints, tips, query)
                      and REFINEMENT_COST * chain.build_seconds < remaining / 2)
            search_deadline = time.monotonic() + remaining / 3 if refine else deadline
            path, outcome = self._search(resolution, start, query, search_deadline, stats, hints)
            if path is not None:
                result = self._trajectory(path, query, timing, max_joint_step, timings)
                if result is not None:
                    return finish(result)
                tried.append({**asdict(resolution), "outcome": "path failed final verification"})
            else:
                tried.append({**asdict(resolution), "outcome": "no verified path in the time given",
                              "expansions": outcome.expansions if outcome else 0})
            if not refine or time.monotonic() >= deadline:
                break
            resolution = resolution.refined()

        timed_out = time.monotonic() >= deadline - 1e-3
        reason = Reason.TIMEOUT if timed_out else Reason.SEARCH_EXHAUSTED
        summary = "; ".join(f"grid {t['base_grid']}, cell {t['lattice_cell']:g} m, step {t['search_step']:g} m: "
                            f"{t['outcome']}" for t in tried)
        return finish(PlanResult(Status.UNKNOWN, names, unknown_reason=reason, tried=tried,
                                 message=f"unknown: no verified trajectory and no proof ({summary})"))

    @staticmethod
    def _goal_hints(tips: StageWorkspace, query: Query) -> np.ndarray:
        """Representatives of the start component's tip cells nearest the goal: IK seeds."""
        rows, cols = np.nonzero(tips.mask)
        distance = np.linalg.norm(tips.lattice.centers(rows, cols) - np.asarray(query.goal), axis=1)
        nearest = np.argsort(distance)[:GOAL_HINT_CELLS]
        hints = tips.representative_configurations(rows[nearest], cols[nearest])
        return hints[~np.isnan(hints).any(axis=1)]

    def _goal_sampled(self, hints: np.ndarray, tips: StageWorkspace, query: Query) -> bool:
        """Does a representative's tip come within its own drift bound (plus a cell) of the goal?"""
        if not len(hints):
            return False
        reach = (self.scene.arm.n - 1) * tips.cell_size / math.sqrt(2.0) + tips.cell_size + query.goal_tolerance
        distance = np.linalg.norm(tip_position(self.scene.arm.link_lengths, hints) - np.asarray(query.goal), axis=1)
        return bool(distance.min() <= reach)

    def _search(self, resolution: Resolution, start: np.ndarray, query: Query, deadline: float, stats: dict,
                hints: np.ndarray):
        """Reduced-space A* for a share of the remaining time, then the joint-space repair grown
        from everything the A* certified. The draws are seeded; the hand-over is by time."""
        timings = stats["time_s"]
        began = time.perf_counter()
        goal = np.asarray(query.goal, dtype=float)
        checker = self._search_checker(float(self.validity.link_clearances(start).min()))
        rng = np.random.default_rng(0)
        targets = goal_configurations(checker, goal, query.goal_tolerance, start, GOAL_CONFIGURATIONS, rng,
                                      hints=hints)
        if len(targets):
            # the cheapest answer first: one straight joint motion onto a goal configuration
            ends = start + wrap_angle(targets - start)
            direct = checker.certify_motions(np.repeat(start[None], len(ends), axis=0), ends)
            if direct.any():
                timings["search"] = timings.get("search", 0.0) + time.perf_counter() - began
                stats["search"] = {"direct": True, "goal_configurations": len(targets)}
                return [start, ends[int(np.argmax(direct))]], None
        settings = SearchSettings(step=resolution.search_step, orientation_bins=resolution.orientation_bins)
        search_deadline = min(deadline, time.monotonic() + min(
            SEARCH_SECONDS, SEARCH_SHARE * max(0.0, deadline - time.monotonic())))
        outcome = ReducedSpaceSearch(checker, settings).run(start, goal, query.goal_tolerance, targets, search_deadline)
        timings["search"] = timings.get("search", 0.0) + time.perf_counter() - began
        stats["search"] = {"expansions": outcome.expansions, "nodes": outcome.nodes,
                           "connect_attempts": outcome.connect_attempts, "goal_configurations": len(targets)}
        path = outcome.path
        if path is None and len(targets) and time.monotonic() < deadline:
            repair_began = time.perf_counter()
            repair = JointSpaceRepair(checker, rng)
            path = repair.run(outcome.tree, targets, deadline)
            if path is not None:
                path = repair.shortcut(path)
            timings["repair"] = timings.get("repair", 0.0) + time.perf_counter() - repair_began
            stats["repair"] = {"found": path is not None}
        return path, outcome

    def _trajectory(self, path, query: Query, timing, max_joint_step, timings) -> PlanResult | None:
        lift_began = time.perf_counter()
        positions = densify(path, max_joint_step)
        timings["lift"] = time.perf_counter() - lift_began
        verify_began = time.perf_counter()
        check = verify_trajectory(self.scene, positions)
        self.validity.link_checks += check.link_checks
        timings["verify"] = time.perf_counter() - verify_began
        tip = tip_position(self.scene.arm.link_lengths, positions[-1])
        if not check.ok or np.linalg.norm(tip - np.asarray(query.goal)) > query.goal_tolerance:
            return None
        trajectory = Trajectory.timed(self.scene.arm.joint_names, positions, *timing)
        return PlanResult(Status.FEASIBLE, self.scene.arm.joint_names, trajectory=trajectory,
                          message=f"feasible: verified trajectory of {len(trajectory.positions)} points, "
                                  f"{trajectory.time_from_start[-1]:.2f} s, min clearance {check.min_clearance:.3f} m")

