"""The planner's proof rules beyond ``stages.certificates``: each returns the Certificate that
proves the query infeasible, or None when the rule proves nothing. A rule only reads: the run
decides when each is worth trying."""
from __future__ import annotations

import math
import time
from dataclasses import asdict

import numpy as np

from fibration_ros.core.resolution import Resolution
from fibration_ros.core.result import Certificate, Reason
from fibration_ros.core.scene import Arm, Query, Scene
from fibration_ros.core.termination import TerminationCondition, never
from fibration_ros.planner.context import RunContext
from fibration_ros.stages import certificates, goal_certificates


def start_outside_limits(arm: Arm, start: np.ndarray) -> Certificate | None:
    """Stage 0: a joint of the start lies outside its limits."""
    outside = arm.outside_limits(start)
    if not outside:
        return None
    joints = [arm.joint_names[i] for i in outside]
    detail = ", ".join(f"{arm.joint_names[i]} = {start[i]:.4f} not in [{arm.lower[i]:g}, {arm.upper[i]:g}]"
                       for i in outside)
    return Certificate(0, Reason.START_OUTSIDE_LIMITS,
                       {"joints": joints, "positions": [float(start[i]) for i in outside],
                        "limits": [list(arm.joint_limits[i]) for i in outside]},
                       f"the start is outside the joint limits ({detail})")


def link1_arc(context: RunContext, query: Query, start: np.ndarray) -> Certificate | None:
    """R_1R from link 1 alone: one link's row of the base grid, about a millisecond, and it
    proves every query whose link 1 is pinned (the base stage's component lies over it)."""
    return _link1_arc_for(context, context.scene, query, start)


def _link1_arc_for(context: RunContext, scene: Scene, query: Query, start: np.ndarray) -> Certificate | None:
    """``link1_arc`` for ``scene``'s arm (the planner's, or a pose goal's first n-1 links)."""
    grid = context.resolution.base_grid
    lengths = scene.arm.link_lengths
    if not context.obstacles_near_link1:
        # nothing within link 1's reach: it turns all the way round, and a full circle of
        # elbows proves nothing that stage 0's reach rules do not
        return None
    start_elbow = lengths[0] * np.array([math.cos(start[0]), math.sin(start[0])])
    if np.linalg.norm(start_elbow - np.asarray(query.goal)) - query.goal_tolerance <= sum(lengths[1:]):
        # the disk of the start's cell holds the start's own elbow, from which the goal is
        # in reach: no arc can prove it, so the row is not worth computing
        return None
    centres = context.stages.link1_arc(grid, float(start[0]))
    if centres is None:
        return None
    l1 = scene.arm.link_lengths[0]
    elbows = l1 * np.stack([np.cos(centres), np.sin(centres)], axis=1)
    return certificates.check_stage_disks(
        scene, query, 1, elbows, l1 * math.pi / grid,
        {"stage_link1_arc_cells": len(centres), **asdict(context.resolution)},
        f"link 1 alone turns through {len(centres)} of {grid} cells of q1 from the start")


def stage_zero(context: RunContext, query: Query, start: np.ndarray, float_clearance: np.ndarray,
               target: Query | None = None) -> Certificate | None:
    """Stage 0 (reach, start in collision, start outside the limits, goal region), then link 1's
    arc: the proofs that need no stage workspace, cheapest first (each only when the ones
    before prove nothing). ``query`` is the point goal (a pose or joint goal's tip relaxation);
    ``target``, the pose or joint goal itself, adds its own rules (``goal_rules``)."""
    scene = context.scene
    # a start certainly free cannot certainly touch: the exact contact test (milliseconds of
    # predicates per plan) runs only for a start the certain clearances leave in doubt
    surely_free = bool((context.validity.certain_clearances(float_clearance, start) > 0).all())
    return (certificates.check_reach(scene, query)
            or (None if surely_free else certificates.check_start(context.validity.link_contacts(start)[0],
                                                                  float_clearance))
            or start_outside_limits(scene.arm, start)
            or goal_zero(scene, target)
            or certificates.check_goal_region(scene, query)
            or wrist_zero(scene, target)
            or link1_arc(context, query, start)
            or wrist_link1_arc(context, target, start))


def goal_zero(scene: Scene, target: Query | None) -> Certificate | None:
    """A joint goal outside the limits or colliding throughout its box; a pose goal's last link
    blocked (``goal_certificates``)."""
    if target is None or target.kind == "point":
        return None
    return (goal_certificates.joints_outside_limits(scene.arm, target)
            or goal_certificates.joints_in_collision(scene, target)
            or goal_certificates.pose_last_link_blocked(scene, target))


def wrist_zero(scene: Scene, target: Query | None) -> Certificate | None:
    """A pose goal's stage-0 point rules on its wrist (``goal_certificates.wrist_problem``)."""
    problem = None if target is None else goal_certificates.wrist_problem(scene, target)
    if problem is None:
        return None
    wrist_scene, wrist = problem
    return goal_certificates.as_wrist(certificates.check_reach(wrist_scene, wrist)
                                      or certificates.check_goal_region(wrist_scene, wrist), target, wrist)


def wrist_link1_arc(context: RunContext, target: Query | None, start: np.ndarray) -> Certificate | None:
    """Link 1's arc against a pose goal's wrist (link 1's arc depends on link 1 alone)."""
    problem = None if target is None else goal_certificates.wrist_problem(context.scene, target)
    if problem is None:
        return None
    wrist_scene, wrist = problem
    return goal_certificates.as_wrist(_link1_arc_for(context, wrist_scene, wrist, start), target, wrist)


def base_component(context: RunContext, query: Query, start: np.ndarray, stats: dict,
                   timings: dict, target: Query | None = None, stop: TerminationCondition = never) -> Certificate | None:
    """R_1R and R_2R from the base component's cells as disks: the base stage's proofs at the
    cost of its occupancy, before any workspace lattice is marked (its time goes to
    ``timings["base_occupancy"]``); for a pose goal the same against its wrist, for a joint
    goal its (q1, q2) box against the start's component of the 2R torus. ``stop``: the
    occupancy's termination condition (Terminated when it says stop)."""
    scene, resolution = context.scene, context.resolution
    began = time.perf_counter()
    samples = context.stages.base_samples(resolution.base_grid, start, stats, stop)
    timings["base_occupancy"] = time.perf_counter() - began
    if samples is None:
        return None
    evidence = {"stage_component_cells": len(samples.cells), **asdict(resolution)}
    certificate = _base_disks(scene, query, samples, evidence)
    if certificate or target is None:
        return certificate
    problem = goal_certificates.wrist_problem(scene, target)
    if problem is not None:
        wrist_scene, wrist = problem
        certificate = goal_certificates.as_wrist(_base_disks(wrist_scene, wrist, samples, dict(evidence)), target, wrist)
    if certificate is None and target.kind == "joints":
        occupancy = context.stages.base_occupancy(resolution.base_grid, stats)
        certificate = goal_certificates.joints_base_component(
            occupancy, occupancy.cell_of(start[0], start[1]), target, evidence)
    return certificate


def _base_disks(scene: Scene, query: Query, samples, evidence: dict) -> Certificate | None:
    return (certificates.check_stage_disks(scene, query, 1, samples.elbows, samples.elbow_uncertainty,
                                           evidence, "the elbows of the start's base component")
            or certificates.check_stage_disks(scene, query, 2, samples.tips, samples.tip_uncertainty,
                                              evidence, "the tips of link 2 over the start's base component"))


def stage(scene: Scene, query: Query, workspace, resolution: Resolution,
          target: Query | None = None, evidence: dict | None = None) -> Certificate | None:
    """Stage m: the goal's tolerance disk is farther than the remaining reach from every
    possible tip of link m (``certificates.check_stage``); for a pose goal the same for its
    wrist at stages 1..n-1, for a joint goal its projection outside stage m's start component
    (``goal_certificates``). ``evidence``: the resolution the stage was built at, when not
    ``resolution``'s (a refinement pass)."""
    evidence = asdict(resolution) if evidence is None else dict(evidence)
    certificate = certificates.check_stage(scene, query, workspace, evidence)
    if certificate or target is None or target.kind == "point":
        return certificate
    problem = goal_certificates.wrist_problem(scene, target)
    if problem is not None and workspace.stage < scene.arm.n:
        wrist_scene, wrist = problem
        certificate = goal_certificates.as_wrist(certificates.check_stage(wrist_scene, wrist, workspace, evidence),
                                                 target, wrist)
    if certificate is None and target.kind == "joints" and workspace.stage >= 3:
        certificate = goal_certificates.joints_fiber_component(scene.arm, target, workspace, evidence)
    return certificate
