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

import time
from dataclasses import asdict

import numpy as np

from fibration_ros.core.result import Certificate, PlanResult
from fibration_ros.core.scene import Query
from fibration_ros.core.termination import Terminated
from fibration_ros.planner import outcomes, proof_rules
from fibration_ros.planner.chain_attempt import FIRST_SLICE_SHARE, ChainAttempt
from fibration_ros.planner.context import RunContext
from fibration_ros.planner.deadline import Deadline
from fibration_ros.search.answer_search import AnswerSearch
from fibration_ros.stages.chain import StageCache

# (nominal seconds of the work clock, about wall seconds on the reference machine)
# the bidirectional slice before the base stage (at most FIRST_SLICE_SHARE of the budget)
PRE_STAGE_SLICE_SECONDS = 0.005
# (wall seconds) the final verification of a path found by the deadline may run this far past
# it: the answer is found, and its check costs little beside the grace every caller is given
# (the node answers within planning_timeout + 1 s)
VERIFY_GRACE_SECONDS = 0.5


class QueryRun:
    """One query against one planner's context, answered once (``run``): a verified feasible
    trajectory, an infeasibility certificate, or ``unknown`` with what was tried. It never runs
    a step it expects to end past the deadline, and every step returns the answer it found or
    None."""

    def __init__(self, context: RunContext, query: Query, deadline: Deadline, limits, max_joint_step,
                 seed: int = 0):
        # ``query``: the point goal every proof and guide of the point goals reads (a pose or a
        # joint goal's tip relaxation, whose goal set holds the goal's: its proofs hold for the
        # goal); ``target``: the goal itself, which adds its own proofs, draws its own goal
        # configurations and decides the answer's end (None for a point goal)
        self.context, self.scene, self.query = context, context.scene, query.tip_relaxation(context.scene.arm)
        self.goal_query = query
        self.target = None if query.kind == "point" else query
        self.deadline, self.limits, self.max_joint_step = deadline, limits, max_joint_step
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
            result = self.context.trajectory(path, self.goal_query, self.limits, self.max_joint_step, self.timings,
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
        goal draw; the first 2 ms of search answer most of the rest before the occupancy, for
        a small delay of the base stage's proofs (docs/performance.md: what the tuning
        constants rest on); a pinned link 1 was proved before either."""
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
            result, refine, chain = ChainAttempt(self, resolution, level, within).run()
            if result or not refine or self.deadline.passed():
                return result
            coarser, coarser_resolution, resolution = chain, resolution, resolution.refined()
        return None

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
