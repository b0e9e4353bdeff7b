"""One query, worked in the order of what an answer costs.

The stage-0 proofs and link 1's arc, one straight motion onto a goal configuration, the base
stage's proofs, a short bidirectional search, then the lifts (the proof attempt) each followed by
a search slice, so whichever answer is cheaper arrives first; once a chain is complete its sets
guide the search, and finer chains follow while the budget allows. When neither a verified
trajectory nor a proof comes, the answer is ``unknown`` with what each level left undecided.

The proofs are ``proof_rules`` (each a Certificate or None), the answers ``outcomes``; this
module only schedules them against the ``Deadline``, whose clock counts work (core/work_clock):
every slice and every decision below is in nominal seconds, so the same scene, query and seed
take the same steps and give the same answer on every run, cached stages or not, unless the
wall clock cuts the run short (the Deadline's termination condition stops the long steps, and
then the run may end otherwise: ``stats["cut_by_wall"]``).
"""
from __future__ import annotations

import math
import time
from dataclasses import asdict

import numpy as np

from fibration_ros.core.kinematics import tip_position
from fibration_ros.core.resolution import Resolution
from fibration_ros.core.result import Certificate, PlanResult
from fibration_ros.core.scene import Query, Scene
from fibration_ros.core.termination import Terminated
from fibration_ros.planner import outcomes, proof_rules
from fibration_ros.planner.context import RunContext
from fibration_ros.planner.deadline import Deadline
from fibration_ros.search.answer_search import AnswerSearch
from fibration_ros.stages.chain import StageCache, base_stage_seconds
from fibration_ros.stages.workspace import StageWorkspace

# (all times here are nominal seconds of the work clock, about wall seconds on the reference
# machine) the reduced-space A* gets this share of the remaining time (at most SEARCH_SECONDS)
# once a chain is complete (docs/performance.md: the search slices)
SEARCH_SHARE = 0.3
SEARCH_SECONDS = 0.03
# bidirectional slices before the base stage and right after it (at most this share of the budget)
PRE_STAGE_SLICE_SECONDS = 0.005
FIRST_SLICE_SECONDS = 0.015
FIRST_SLICE_SHARE = 0.1
# after each lift the search gets this share of the lift's time, so a proof costs at most
# 1.5x its stages and an answer the search finds costs at most 3x its search
SLICE_PER_LIFT = 0.5
MIN_SLICE_SECONDS = 0.003
# a finer chain is built for a proof (the search already had a third of the time): smaller slices
REFINED_SLICE_PER_LIFT = 0.2
# A refined level halves the lattice cell and doubles the grid and fiber, but its lifts stay
# inside the coarser level's sets: about 3x the coarser level's stage work (a global refinement
# is 8x). It follows when that fits this share of the remaining time.
REFINEMENT_COST = 3.0
REFINEMENT_SHARE = 2 / 3
# (wall seconds) the final verification of a path found by the deadline may run this far past
# it: the answer is found, and its check costs little beside the grace every caller is given
# (the node answers within planning_timeout + 1 s)
VERIFY_GRACE_SECONDS = 0.5
# a start side of this many nodes once a chain is complete and its searches ran: not one
# motion out of the start was certified, so a finer chain is the better use of the time
STUCK_START_NODES = 1


def goal_sampled(scene: Scene, search: AnswerSearch, tips: StageWorkspace, query: Query) -> bool:
    """Does a representative's tip come within its own drift bound (plus a cell) of the goal?"""
    hints = search.representative_hints(tips)
    if not len(hints):
        return False
    reach = (scene.arm.n - 1) * tips.cell_size / math.sqrt(2.0) + tips.cell_size + query.goal_tolerance
    distance = np.linalg.norm(tip_position(scene.arm.link_lengths, hints) - np.asarray(query.goal), axis=1)
    return bool(distance.min() <= reach)


class QueryRun:
    """One query against one planner's context, answered once (``run``): a verified feasible
    trajectory, an infeasibility certificate, or ``unknown`` with what was tried. It never runs
    a step it expects to end past the deadline, and every step returns the answer it found or
    None."""

    def __init__(self, context: RunContext, query: Query, deadline: Deadline, timing, max_joint_step,
                 seed: int = 0):
        # ``query``: the point goal every proof and guide of the point goals reads (a pose or a
        # joint goal's tip relaxation, whose goal set holds the goal's: its proofs hold for the
        # goal); ``target``: the goal itself, which adds its own proofs, draws its own goal
        # configurations and decides the answer's end (None for a point goal)
        self.context, self.scene, self.query = context, context.scene, query.tip_relaxation(context.scene.arm)
        self.goal_query = query
        self.target = None if query.kind == "point" else query
        self.deadline, self.timing, self.max_joint_step = deadline, timing, max_joint_step
        self.seed = seed   # the search's random draws
        self.timings: dict[str, float] = {}
        self.checks_before = context.link_checks()
        self.stats: dict = {"time_s": self.timings, "stage_link_checks": 0, "resolution": asdict(context.resolution)}
        self.start = np.asarray(query.start, dtype=float)
        self.tried: list[dict] = []
        self.search: AnswerSearch | None = None
        self.base_checked = False   # the base stage's proofs were tried (on cached stages)
        self.first_slice = True     # the first slice after R_2R is still to come

    def run(self) -> PlanResult:
        return (self.trivial_proofs() or self.cheap_searches() or self.stage_attempts()
                or self.unknown())

    # ---- answers ---------------------------------------------------------------------------
    def finish(self, result: PlanResult) -> PlanResult:
        self.timings["total"] = self.deadline.elapsed()
        self.stats["work_clock_s"] = self.deadline.spent()   # the schedule's time (core/work_clock)
        # the wall clock stopped or skipped a step the count would have run: only then can the
        # same inputs and seed give another answer on another run
        self.stats["cut_by_wall"] = self.deadline.clock.cut_by_wall
        context = self.context
        self.stats["collision_checks"] = self.stats["stage_link_checks"] + context.link_checks() - self.checks_before
        n, samples = self.scene.arm.n, context.resolution.fiber_samples
        self.stats["full_grid_link_checks"] = n * float(samples) ** n
        result.stats = self.stats
        return result

    def infeasible(self, certificate: Certificate | None) -> PlanResult | None:
        if certificate is None:
            return None
        certificate.evidence.setdefault("goal_kind", self.goal_query.kind)
        return self.finish(outcomes.infeasible(self.scene.arm, certificate, self.goal_query))

    def answer(self, path) -> PlanResult | None:
        """The verified trajectory of a found path (None, noted, when it fails verification)."""
        if path is None:
            return None
        # when the search had its first path (raw, as a sampling planner's first solution)
        self.timings.setdefault("first_path", self.deadline.elapsed())
        search_seconds = self.deadline.spent()
        shortcut_began = time.perf_counter()
        if not self.deadline.clock.out_of_time():   # past the wall limit the raw path is checked at once
            path = self.search.polish(path, search_seconds, self.deadline.at)
        self.timings["shortcut"] = time.perf_counter() - shortcut_began
        self.stats["search"] = self.search.summary()
        try:
            result = self.context.trajectory(path, self.goal_query, self.timing, self.max_joint_step, self.timings,
                                             self.deadline.termination_after(VERIFY_GRACE_SECONDS))
        except Terminated:
            # a verification cut short verified nothing: no answer from this path
            self.tried.append({**asdict(self.context.resolution), "outcome": "time ran out verifying a found path"})
            return None
        if result is None:
            self.tried.append({**asdict(self.context.resolution), "outcome": "path failed final verification"})
            return None
        return self.finish(result)

    def grow(self, seconds: float) -> PlanResult | None:
        """A bidirectional search slice of ``seconds`` (never past the deadline)."""
        return self.answer(self.search.grow(self.deadline.within(seconds)))

    # ---- the cheap proofs ------------------------------------------------------------------
    def trivial_proofs(self) -> PlanResult | None:
        """Stage 0 (reach, start, limits, goal region), link 1's arc, and the stages this
        planner has cached already."""
        context, scene, query = self.context, self.scene, self.query
        float_clearance = context.validity.float_clearances(self.start)[0]
        start_clearance = context.validity.certain_clearances(float_clearance, self.start)
        certificate = proof_rules.stage_zero(context, query, self.start, float_clearance, self.target)
        self.timings["trivial_checks"] = self.deadline.elapsed()
        if certificate:
            return self.infeasible(certificate)
        if not (start_clearance > 0).all():
            return self.finish(outcomes.start_in_near_contact(scene.arm, self.tried, float_clearance,
                                                              start_clearance))
        if context.resolution in context.resolutions_built:
            # this planner built stages before: the ones already cached prove for free
            chain = self._cached_chain()
            self.base_checked = chain is not None
            for m in range(1, (chain.built if chain else 0) + 1):
                result = self.infeasible(proof_rules.stage(scene, query, chain.get(m, self.stats),
                                                           context.resolution, self.target))
                if result:
                    return result
        checker = context.search_checker(float(start_clearance.min()))
        self.search = AnswerSearch(checker, query.goal, query.goal_tolerance, self.start, seed=self.seed,
                                   heuristics=context.heuristics, target=self.target, clock=self.deadline.clock)
        return None

    def _cached_chain(self):
        """The chain of the stages cached for this start (None when its base cell is blocked,
        or when building what is missing of its base stage ran out of time)."""
        try:
            return self.context.stages.chain(self.context.resolution, self.start, self.stats,
                                             stop=self.deadline.terminated)
        except Terminated:
            return None

    def base_proofs(self) -> PlanResult | None:
        """The base stage's proofs, once per run (not again where cached stages were tried)."""
        if self.base_checked:
            return None
        self.base_checked = True
        try:
            return self.infeasible(proof_rules.base_component(self.context, self.query, self.start, self.stats,
                                                              self.timings, self.target, self.deadline.terminated))
        except Terminated:
            return None   # the occupancy ran out of time: the stages will say so

    # ---- the cheap searches ----------------------------------------------------------------
    def cheap_searches(self) -> PlanResult | None:
        """One straight motion onto a goal configuration, 2 ms of bidirectional search, the
        base stage's proofs, 3 ms more search, before any lattice stage: many queries need no
        more. The motion goes first: it answers the easy feasible queries at the cost of the
        goal draw; the first 2 ms of search answer most of the rest before the occupancy (13 ms
        at 256^2) and cost the base stage's proofs about 3 ms; a pinned link 1 was proved
        before either."""
        slice_seconds = min(PRE_STAGE_SLICE_SECONDS, FIRST_SLICE_SHARE * self.deadline.budget)
        return (self.answer(self.search.direct()) or self.grow(0.4 * slice_seconds)
                or self.base_proofs() or self.grow(0.6 * slice_seconds))

    # ---- the stage attempts ----------------------------------------------------------------
    def stage_attempts(self) -> PlanResult | None:
        """The chain at the planner's resolution, then finer ones while they fit the budget,
        each restricted to the one before (a local refinement: its work and its sets stay
        inside the coarser sets, so it only ever closes the gap between them and the goal)."""
        resolution, coarser, coarser_resolution = self.context.resolution, None, None
        for level in range(self.context.max_refinements + 1):
            within = coarser if coarser is not None and StageCache.nests(resolution, coarser_resolution) else None
            result, refine, chain = self.stage_attempt(resolution, level, within)
            if result or not refine or self.deadline.passed():
                return result
            coarser, coarser_resolution, resolution = chain, resolution, resolution.refined()
        return None

    def stage_attempt(self, resolution: Resolution, level: int, within) -> tuple[PlanResult | None, bool, object]:
        """One chain: its proofs with search slices between the lifts, then the searches it
        guides. Returns (answer, whether a finer chain should follow, the chain); notes in
        ``tried`` what the level left undecided."""
        entry = {**asdict(resolution), "level": level, "within_level": None if within is None else level - 1}
        chain = self._base_chain(resolution, within, entry)
        if chain is None:
            return None, False, None
        result, complete = self._lifts(chain, resolution, level, within, entry)
        if result or not complete:
            return result, False, chain
        self.stats["stage_cells"] = [stage.cell_count for stage in chain.stages]
        result, refine = self.guided_searches(chain, resolution, level)
        if result is None:
            self.tried.append({**entry, **outcomes.closest(self.scene.arm, self.query, chain.stages),
                               "outcome": "no verified path in the time given"})
        return result, refine, chain

    def _base_chain(self, resolution: Resolution, within, entry: dict):
        """The level's chain with its base stage built, or None (noted in ``tried``): a finer
        base stage that would not fit, a start cell blocked, or the deadline's stop."""
        # a finer base stage costs about REFINEMENT_COST times the coarser one; a lift's nominal
        # cost is known from the stage it lifts (chain.stage_seconds). A stage that would not
        # fit is not started, cached or not (the same schedule either way); skipping one only
        # leaves the answer unknown.
        base_seconds = (REFINEMENT_COST * within.stage_seconds(2) if within is not None
                        else base_stage_seconds(resolution.base_grid))
        if within is not None and not self.deadline.fits(base_seconds):
            self.tried.append({**entry, "outcome": f"not started: its base stage (about {base_seconds:.2f} s) "
                                                   f"would overrun the budget"})
            return None
        stage_began = time.perf_counter()
        try:
            chain = self.context.stages.chain(resolution, self.start, self.stats, within=within,
                                              stop=self.deadline.terminated)
        except Terminated:
            self.tried.append({**entry, "outcome": "time ran out building the base stage"})
            return None
        finally:
            self.timings["stages"] = self.timings.get("stages", 0.0) + time.perf_counter() - stage_began
        self.context.resolutions_built.add(resolution)
        self.deadline.charge(base_seconds)
        if chain is None:
            # the exact check said the start is free, yet its whole cell counts as blocked:
            # only possible through rounding, so claim nothing
            self.tried.append({**entry, "outcome": "start cell blocked"})
        return chain

    def _lifts(self, chain, resolution: Resolution, level: int, within, entry: dict) -> tuple[PlanResult | None, bool]:
        """R_1R .. R_nR, each followed by its proof attempt and a search slice. Returns (the
        answer, whether every stage was built); a lift that would not fit, or that the
        deadline stopped, ends the level (noted in ``tried``)."""
        scene, query, stats = self.scene, self.query, self.stats
        for m in range(1, scene.arm.n + 1):
            lift_seconds = chain.stage_seconds(m) if m >= 3 else 0.0
            # a lift is the unit of stage work that can be skipped when the budget is gone
            fits = m < 3 or self.deadline.fits(lift_seconds, self._wall_estimate(chain, within, m))
            stage_began = time.perf_counter()
            try:
                stage = chain.get(m, stats, self.deadline.terminated) if fits else None
            except Terminated:
                stage = None
            if stage is None:
                self.timings["stages"] += time.perf_counter() - stage_began
                stats["stage_cells"] = [stage.cell_count for stage in chain.stages]
                built = f"R_1R..R_{m - 1}R of R_{scene.arm.n}R"
                outcome = (f"time ran out after building {built}" if not self.deadline.fits(0.0) else
                           f"stopped after building {built}: the next lift (about {lift_seconds:.2f} s) "
                           f"would overrun the budget")
                self.tried.append({**entry, **outcomes.closest(scene.arm, query, chain.stages[:m - 1]),
                                   "outcome": outcome})
                return None, False
            self.deadline.charge(lift_seconds)
            certificate = proof_rules.stage(scene, query, stage, resolution, self.target)
            self.timings["stages"] += time.perf_counter() - stage_began
            result = self.infeasible(certificate) or self._slice_after(m, lift_seconds, level)
            if result:
                return result, True
        return None, True

    @staticmethod
    def _wall_estimate(chain, within, m: int) -> float:
        """What lifting stage m is expected to take on the wall, from what the stages before it
        took (0 where already built): a finer stage about REFINEMENT_COST times the coarser
        one; on the first level the lift before it times the square root of how many more cells
        it lifts (the full ratio overshot 3x on a 24 m 4R arm), the first lift about the base
        stage. Only the wall-side check reads it, so it decides alone only where the wall
        budget is short, the one case where the schedule may differ between runs."""
        if chain.built >= m:
            return 0.0
        if within is not None:
            return REFINEMENT_COST * within.measured_seconds(m)
        if m == 3:
            return chain.measured_seconds(2)
        stages = chain.stages
        return chain.measured_seconds(m - 1) * math.sqrt(stages[m - 2].cell_count / max(1, stages[m - 3].cell_count))

    def _slice_after(self, m: int, lift_seconds: float, attempt: int) -> PlanResult | None:
        """The search slice that follows stage m's proof attempt (its lift's nominal cost
        ``lift_seconds``, cached or not)."""
        if m == 2 and self.first_slice:
            # R_1R and R_2R came with the base stage: their proofs are cheap, so they go
            # before the first search slice
            self.first_slice = False
            return self.grow(min(FIRST_SLICE_SECONDS, FIRST_SLICE_SHARE * self.deadline.budget))
        if m > 2:
            share = SLICE_PER_LIFT if attempt == 0 else REFINED_SLICE_PER_LIFT
            return self.grow(max(MIN_SLICE_SECONDS, share * lift_seconds))
        return None

    def guided_searches(self, chain, resolution: Resolution, attempt: int) -> tuple[PlanResult | None, bool]:
        """The complete chain guides the search: goal seeds from its sets, then the A* inside
        the start's R_(n-1)R. Then the search gets a third of the remaining time (half when a
        stage sample comes near the goal, where a path is likelier) and finer stages follow when
        they (about REFINEMENT_COST times this chain) fit in REFINEMENT_SHARE of the remaining
        time, and always when the search is stuck at the start. A stage sample near the goal is
        a cell centre, not a reachable arm: keeping all the time for the search there would
        leave scenes unknown that the finer chain proves in a fraction of the time."""
        n, search, stats = self.scene.arm.n, self.search, self.stats
        tips, pivots = chain.get(n, stats), chain.get(n - 1, stats)
        result = self.answer(search.guide(tips, pivots))
        if result:
            return result, False
        remaining = self.deadline.remaining()
        result = self.answer(search.reduced(resolution, self._a_star_seconds(), self.deadline.at, pivots))
        if result:
            return result, False
        finer_possible = attempt < self.context.max_refinements
        if finer_possible and len(search.repair.start_nodes) <= STUCK_START_NODES:
            # the search is stuck at the start even after the A*: the time gains it nothing, so
            # the finer chain takes it whatever it costs (its lifts stop before the deadline,
            # and slices between them give the search its turns)
            return None, True
        refine = finer_possible and REFINEMENT_COST * chain.build_seconds < REFINEMENT_SHARE * remaining
        # a stage sample near the goal makes a path likely: the search gets half the time first
        share = 1 / 2 if goal_sampled(self.scene, search, tips, self.query) else 1 / 3
        search_seconds = share * remaining if refine else self.deadline.remaining()
        result = self.grow(search_seconds)
        if result:
            return result, False
        return None, refine

    def _a_star_seconds(self) -> float:
        return min(SEARCH_SECONDS, SEARCH_SHARE * max(0.0, self.deadline.remaining()))

    # ---- neither ---------------------------------------------------------------------------
    def unknown(self) -> PlanResult:
        """The rest of the budget to the search (unless the stages ran out of it), then
        ``unknown`` with what each resolution tried and how far the search came."""
        if not self.deadline.passed():
            # nothing left to refine (or no finer stage fits): the search keeps the rest of the budget
            result = self.answer(self.search.grow(self.deadline.at))
            if result:
                return result
        summary = self.search.summary()
        self.stats["search"] = summary
        timed_out = self.deadline.passed() or self.deadline.remaining() <= 1e-3
        return self.finish(outcomes.unknown(self.scene.arm, self.tried, summary, timed_out))
