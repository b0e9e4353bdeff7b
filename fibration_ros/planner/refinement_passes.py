"""Refinement passes of one query run, taking turns with the search.

Where the chain at the planner's resolution leaves the answer undecided, a pass refines the chain
where it is uncertain (``stages/refinement``: the base stage on a grid twice as fine, each lift's
uncertain pairs of the start's component split down to depth d), d = 1, 2, .. up to the
planner's ``max_refinements``. Which goes first, the next pass or more search, is chosen from
what the run has seen:

- the pass first when the search is stuck at the start (not one motion out of it certified even
  after the chain's guided searches: more time gives it nothing), or when the pass is expected to
  cost no more than the search has had so far;
- else, when the pass is expected to fit, the search first, for as long as the pass is expected
  to cost (at most half the remaining time); then the pass.

So on a scene the coarse chain cannot decide the run never spends most of its budget searching
before it refines, and on one the search answers it never spends most of it refining: each side
waits at most as long as the other has had. A pass is estimated before it starts from the coarse
chain (its component pairs, a share of them uncertain) and, once a pass has run, from what that
one split. A pass is not started when its first steps (its base occupancy and its first lift's
level 0) would not fit the budget, each later lift starts only when its level 0 fits, and a lift
splits its uncertain pairs only when their cost fits (else it stays as refined as it got, which is
sound, only looser): the estimate orders the work, what the pass does bounds it. Every cost here
is nominal (the work clock's), charged from counts, so the schedule is the same on every run of a
query.
"""
from __future__ import annotations

from dataclasses import asdict

from fibration_ros.core.resolution import RESOLUTION_LIMITS
from fibration_ros.core.result import PlanResult
from fibration_ros.core.termination import Terminated
from fibration_ros.planner import outcomes, proof_rules
from fibration_ros.stages.chain import LIFT_PAIR_SECONDS, LIFT_SECONDS, StageChain, base_stage_seconds
from fibration_ros.stages.refinement import RefinedChain, RefinedLiftStats

# nominal costs of a refined lift (s, see core/work_clock): each uncertain pair split (its eight
# children classified and joined to the component), each sub-cell whose orientations are
# computed (against the obstacles, at its level's bins); its level 0 costs a lift twice over
# (the blocked rows and the touching rows)
SPLIT_SECONDS = 1.2e-5
SUB_CELL_SECONDS = 2e-5
# before any pass the lifts' uncertain pairs are unknown: about this share of the coarse
# components' pairs; each level deeper splits about this many times as many
UNCERTAIN_SHARE = 0.1
DEEPER_GROWTH = 5.0
# a pass's first steps may take at most this share of the remaining time
PASS_SHARE = 2 / 3
# the search that goes first gets at most this share of the remaining time, so the pass it
# waits for still fits (a pass's estimate before any pass has run can be 10x what it does)
SEARCH_FIRST_SHARE = 0.5
# the search is stuck when its start side has this many nodes after the chain's guided searches
STUCK_START_NODES = 1


def level_zero_seconds(cells: int, samples: int) -> float:
    """A refined lift's level 0 (its pairs classified twice) lifting a stage of ``cells``."""
    return LIFT_SECONDS + 2 * LIFT_PAIR_SECONDS * cells * samples


def lift_seconds(stats: RefinedLiftStats, samples: int) -> float:
    """A refined lift's nominal cost, from what it did."""
    return (LIFT_SECONDS + 2 * LIFT_PAIR_SECONDS * stats.level_zero_pairs + SPLIT_SECONDS * sum(stats.split)
            + SUB_CELL_SECONDS * stats.sub_cells)


class RefinementPasses:
    """The passes of one query run after its coarse ``chain`` (``run``: an answer or None)."""

    def __init__(self, query_run, chain: StageChain):
        self.query_run, self.chain = query_run, chain
        resolution = query_run.context.resolution
        self.grid = min(RESOLUTION_LIMITS["base_grid"][1], 2 * resolution.base_grid)
        self.last_splits: list[int] | None = None   # per lift, what the last pass split
        self.passes: list[dict] = []
        query_run.stats["refinement_passes"] = self.passes

    def run(self) -> PlanResult | None:
        run = self.query_run
        for depth in range(1, run.context.max_refinements + 1):
            estimate = self.estimate(depth)
            if not self.fits(self.first_steps()):
                return self.not_started(depth, estimate)
            if self.fits(estimate) and not self.refine_first(estimate):
                # the search first, as long as the pass is expected to take, leaving it room
                result = run.grow(min(estimate, SEARCH_FIRST_SHARE * run.deadline.remaining()))
                if result is not None:
                    return result
                if not self.fits(self.first_steps()):
                    return self.not_started(depth, estimate)
            result = self.run_pass(depth)
            if result is not None or run.deadline.passed():
                return result
        return None

    def fits(self, seconds: float) -> bool:
        deadline = self.query_run.deadline
        return deadline.fits(seconds) and seconds <= PASS_SHARE * deadline.remaining()

    def refine_first(self, estimate: float) -> bool:
        run = self.query_run
        tree = run.search.repair
        stuck = tree.rounds > 0 and len(tree.start_nodes) <= STUCK_START_NODES
        return stuck or estimate <= run.search_spent

    def estimate(self, depth: int) -> float:
        """The pass's expected nominal cost: its base occupancy, and per lift its level 0 and its
        splits (a share of the coarse component's pairs, or the last pass's splits, grown)."""
        stages, samples = self.chain.stages, self.chain.samples
        seconds = base_stage_seconds(self.grid)
        for index, m in enumerate(range(3, len(stages) + 1)):
            pairs = stages[m - 2].cell_count * samples
            if self.last_splits is None:
                splits = UNCERTAIN_SHARE * pairs * sum(DEEPER_GROWTH ** j for j in range(depth))
            else:
                splits = DEEPER_GROWTH * self.last_splits[index]
            seconds += LIFT_SECONDS + 2 * LIFT_PAIR_SECONDS * pairs + (SPLIT_SECONDS + SUB_CELL_SECONDS / 2) * splits
        return seconds

    def first_steps(self) -> float:
        """What a pass must spend before it can split anything: its base occupancy and its first
        lift's level 0 (from the coarse stage it refines, which holds the refined one's cells
        about as well). Later lifts start only when their own level 0 fits (``run_pass``), and
        splits only when their cost fits (``may_split``), so a pass stays within the budget."""
        stages, samples = self.chain.stages, self.chain.samples
        seconds = base_stage_seconds(self.grid)
        if len(stages) >= 3:
            seconds += level_zero_seconds(stages[1].cell_count, samples)
        return seconds

    def not_started(self, depth: int, estimate: float) -> None:
        run = self.query_run
        run.tried.append({**asdict(run.context.resolution), "base_grid": self.grid, "refined_depth": depth,
                          "outcome": f"not started: the pass (about {estimate:.2f} s) would overrun the budget"})
        return None

    def may_split(self, count: int) -> bool:
        """May a lift split ``count`` uncertain pairs (their cost within the budget's share)?"""
        return self.fits((SPLIT_SECONDS + SUB_CELL_SECONDS / 2) * count)

    def run_pass(self, depth: int) -> PlanResult | None:
        """Refine the chain to ``depth`` stage by stage, trying each stage's proofs."""
        run = self.query_run
        n, key = run.scene.arm.n, f"refine_depth_{depth}"
        try:
            with run.step(key):
                occupancy = run.context.stages.base_occupancy(self.grid, run.stats, run.deadline.terminated)
        except Terminated:
            run.tried.append({**asdict(run.context.resolution), "base_grid": self.grid, "refined_depth": depth,
                              "outcome": "time ran out building the refinement's base occupancy"})
            return None
        run.deadline.charge(base_stage_seconds(self.grid))
        refined = RefinedChain(run.scene, self.chain, occupancy, depth, run.context.stages.blocked, self.may_split,
                               run.deadline.terminated)
        record = {"depth": depth, "base_grid": self.grid, "stages": [], "decided_at_stage": None}
        self.passes.append(record)
        evidence = {**asdict(run.context.resolution), "base_grid": self.grid, "refined_depth_allowed": depth}
        samples = self.chain.samples
        for m in range(1, n + 1):
            if m >= 3 and not run.deadline.fits(level_zero_seconds(refined.stages[-1].cell_count, samples)):
                run.tried.append({**evidence, "refined_depth": depth, "outcome": f"stopped after refining "
                                  f"R_1R..R_{m - 1}R: the next lift would overrun the budget"})
                return None
            try:
                with run.step(key):
                    stage = refined.get(m)
            except Terminated:   # a refined lift cut short is not kept
                run.tried.append({**evidence, "refined_depth": depth, "outcome": f"time ran out refining R_{m}R"})
                return None
            if stage is None:
                run.tried.append({**evidence, "refined_depth": depth, "outcome": "start cell blocked"})
                return None
            self._record(refined, stage, record)
            with run.step("stage_proofs"):
                certificate = proof_rules.stage(run.scene, run.query, stage, run.context.resolution, run.target,
                                                evidence)
            if certificate is not None:
                record["decided_at_stage"] = m
                return run.infeasible(certificate)
            if run.deadline.passed():
                break
        self.last_splits = [sum(refined.lift_stats[m].split) for m in range(3, refined.built + 1)]
        run.tried.append({**evidence, "refined_depth": depth, **outcomes.closest(run.scene.arm, run.query,
                                                                                 refined.stages),
                          "outcome": "refined where uncertain: no proof"})
        return None

    def _record(self, refined: RefinedChain, stage, record: dict) -> None:
        """Charge the stage's nominal cost and note the depth it reached."""
        stats = refined.lift_stats.get(stage.stage)
        if stats is not None:
            self.query_run.deadline.charge(lift_seconds(stats, self.chain.samples))
        record["stages"].append({"stage": stage.stage, "depth": stage.evidence.get("refined_depth", 0),
                                 "cells": stage.cell_count,
                                 **({} if stats is None else {"split": stats.split, "blocked": stats.blocked,
                                                              "component_leaves": stats.component_leaves})})
