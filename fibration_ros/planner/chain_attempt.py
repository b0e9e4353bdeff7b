"""One chain of stage workspaces worked for a query (``ChainAttempt``): its proofs with search
slices between the lifts, then the searches the complete chain guides, and whether a finer
chain should follow. A step of the query run (query_run.QueryRun), whose deadline, search and
notes it uses; every slice and every "does it fit" is in nominal seconds of the run's work clock.
"""
from __future__ import annotations

import math
import time
from dataclasses import asdict

import numpy as np

from fibration_ros.core.kinematics import tip_position
from fibration_ros.core.resolution import Resolution
from fibration_ros.core.result import PlanResult
from fibration_ros.core.scene import Query, Scene
from fibration_ros.core.termination import Terminated
from fibration_ros.planner import outcomes, proof_rules
from fibration_ros.search.answer_search import AnswerSearch
from fibration_ros.stages.chain import base_stage_seconds
from fibration_ros.stages.workspace import StageWorkspace

# (all times here are nominal seconds of the work clock, about wall seconds on the reference
# machine) the reduced-space A* gets this share of the remaining time (at most SEARCH_SECONDS)
# once a chain is complete (docs/performance.md: the search slices)
SEARCH_SHARE = 0.3
SEARCH_SECONDS = 0.03
# the bidirectional slice right after the base stage (at most this share of the budget, as the
# one before it: query_run)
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


class ChainAttempt:
    """The chain at ``resolution`` for ``query_run`` at refinement ``level``, restricted to the
    coarser chain ``within`` (None on the first level); ``run`` works it once."""

    def __init__(self, query_run, resolution: Resolution, level: int, within):
        self.query_run, self.resolution, self.level, self.within = query_run, resolution, level, within

    def run(self) -> tuple[PlanResult | None, bool, object]:
        """One chain: its proofs with search slices between the lifts, then the searches it
        guides. Returns (answer, whether a finer chain should follow, the chain); notes in
        ``tried`` what the level left undecided."""
        run, resolution, level, within = self.query_run, self.resolution, self.level, self.within
        entry = {**asdict(resolution), "level": level, "within_level": None if within is None else level - 1}
        chain = self._base_chain(entry)
        if chain is None:
            return None, False, None
        result, complete = self._lifts(chain, entry)
        if result or not complete:
            return result, False, chain
        run.stats["stage_cells"] = [stage.cell_count for stage in chain.stages]
        result, refine = self._guided_searches(chain)
        if result is None:
            run.tried.append({**entry, **outcomes.closest(run.scene.arm, run.query, chain.stages),
                              "outcome": "no verified path in the time given"})
        return result, refine, chain

    def _base_chain(self, entry: dict):
        """The level's chain with its base stage built, or None (noted in ``tried``): a finer
        base stage that would not fit, a start cell blocked, or the deadline's stop."""
        run, resolution, within = self.query_run, self.resolution, self.within
        # a finer base stage costs about REFINEMENT_COST times the coarser one; a lift's nominal
        # cost is known from the stage it lifts (chain.stage_seconds). A stage that would not
        # fit is not started, cached or not (the same schedule either way); skipping one only
        # leaves the answer unknown.
        base_seconds = (REFINEMENT_COST * within.stage_seconds(2) if within is not None
                        else base_stage_seconds(resolution.base_grid))
        if within is not None and not run.deadline.fits(base_seconds):
            run.tried.append({**entry, "outcome": f"not started: its base stage (about {base_seconds:.2f} s) "
                                                   f"would overrun the budget"})
            return None
        stage_began = time.perf_counter()
        try:
            chain = run.context.stages.chain(resolution, run.start, run.stats, within=within,
                                             stop=run.deadline.terminated)
        except Terminated:
            run.tried.append({**entry, "outcome": "time ran out building the base stage"})
            return None
        finally:
            run.timings["stages"] = run.timings.get("stages", 0.0) + time.perf_counter() - stage_began
        run.context.resolutions_built.add(resolution)
        run.deadline.charge(base_seconds)
        if chain is None:
            # the exact check said the start is free, yet its whole cell counts as blocked:
            # only possible through rounding, so claim nothing
            run.tried.append({**entry, "outcome": "start cell blocked"})
        return chain

    def _lifts(self, chain, entry: dict) -> tuple[PlanResult | None, bool]:
        """R_1R .. R_nR, each followed by its proof attempt and a search slice. Returns (the
        answer, whether every stage was built); a lift that would not fit, or that the
        deadline stopped, ends the level (noted in ``tried``)."""
        run, within = self.query_run, self.within
        scene, query, stats = run.scene, run.query, run.stats
        for m in range(1, scene.arm.n + 1):
            lift_seconds = chain.stage_seconds(m) if m >= 3 else 0.0
            # a lift is the unit of stage work that can be skipped when the budget is gone
            fits = m < 3 or run.deadline.fits(lift_seconds, self._wall_estimate(chain, within, m))
            stage_began = time.perf_counter()
            try:
                stage = chain.get(m, stats, run.deadline.terminated) if fits else None
            except Terminated:
                stage = None
            if stage is None:
                run.timings["stages"] += time.perf_counter() - stage_began
                stats["stage_cells"] = [stage.cell_count for stage in chain.stages]
                built = f"R_1R..R_{m - 1}R of R_{scene.arm.n}R"
                outcome = (f"time ran out after building {built}" if not run.deadline.fits(0.0) else
                           f"stopped after building {built}: the next lift (about {lift_seconds:.2f} s) "
                           f"would overrun the budget")
                run.tried.append({**entry, **outcomes.closest(scene.arm, query, chain.stages[:m - 1]),
                                  "outcome": outcome})
                return None, False
            run.deadline.charge(lift_seconds)
            certificate = proof_rules.stage(scene, query, stage, self.resolution, run.target)
            run.timings["stages"] += time.perf_counter() - stage_began
            result = run.infeasible(certificate) or self._slice_after(m, lift_seconds)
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

    def _slice_after(self, m: int, lift_seconds: float) -> PlanResult | None:
        """The search slice that follows stage m's proof attempt (its lift's nominal cost
        ``lift_seconds``, cached or not)."""
        run = self.query_run
        if m == 2 and run.first_slice:
            # R_1R and R_2R came with the base stage: their proofs are cheap, so they go
            # before the first search slice
            run.first_slice = False
            return run.grow(min(FIRST_SLICE_SECONDS, FIRST_SLICE_SHARE * run.deadline.budget))
        if m > 2:
            share = SLICE_PER_LIFT if self.level == 0 else REFINED_SLICE_PER_LIFT
            return run.grow(max(MIN_SLICE_SECONDS, share * lift_seconds))
        return None

    def _guided_searches(self, chain) -> tuple[PlanResult | None, bool]:
        """The complete chain guides the search: goal seeds from its sets, then the A* inside
        the start's R_(n-1)R. Then the search gets a third of the remaining time (half when a
        stage sample comes near the goal, where a path is likelier) and finer stages follow when
        they (about REFINEMENT_COST times this chain) fit in REFINEMENT_SHARE of the remaining
        time, and always when the search is stuck at the start. A stage sample near the goal is
        a cell centre, not a reachable arm: keeping all the time for the search there would
        leave scenes unknown that the finer chain proves in a fraction of the time."""
        run, resolution, attempt = self.query_run, self.resolution, self.level
        n, search, stats = run.scene.arm.n, run.search, run.stats
        tips, pivots = chain.get(n, stats), chain.get(n - 1, stats)
        result = run.answer(search.guide(tips, pivots))
        if result:
            return result, False
        remaining = run.deadline.remaining()
        result = run.answer(search.reduced(resolution, self._a_star_seconds(), run.deadline.at, pivots))
        if result:
            return result, False
        finer_possible = attempt < run.context.max_refinements
        if finer_possible and len(search.repair.start_nodes) <= STUCK_START_NODES:
            # the search is stuck at the start even after the A*: the time gains it nothing, so
            # the finer chain takes it whatever it costs (its lifts stop before the deadline,
            # and slices between them give the search its turns)
            return None, True
        refine = finer_possible and REFINEMENT_COST * chain.build_seconds < REFINEMENT_SHARE * remaining
        # a stage sample near the goal makes a path likely: the search gets half the time first
        share = 1 / 2 if goal_sampled(run.scene, search, tips, run.query) else 1 / 3
        search_seconds = share * remaining if refine else run.deadline.remaining()
        result = run.grow(search_seconds)
        if result:
            return result, False
        return None, refine

    def _a_star_seconds(self) -> float:
        return min(SEARCH_SECONDS, SEARCH_SHARE * max(0.0, self.query_run.deadline.remaining()))
