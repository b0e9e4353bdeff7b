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
from fibration_ros.planner.context import RunContext
from fibration_ros.stages import certificates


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
    scene = context.scene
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


def stage_zero(context: RunContext, query: Query, start: np.ndarray, float_clearance: np.ndarray) -> Certificate | None:
    """Stage 0 (reach, start in collision, start outside the limits, goal region), then link 1's
    arc: the proofs that need no stage workspace, cheapest first (each only when the ones
    before prove nothing)."""
    scene = context.scene
    return (certificates.check_reach(scene, query)
            or certificates.check_start(context.validity.link_contacts(start)[0], float_clearance)
            or start_outside_limits(scene.arm, start)
            or certificates.check_goal_region(scene, query)
            or link1_arc(context, query, start))


def base_component(context: RunContext, query: Query, start: np.ndarray, stats: dict,
                   timings: dict) -> Certificate | None:
    """R_1R and R_2R from the base component's cells as disks: the base stage's proofs at the
    cost of its occupancy, before any workspace lattice is marked (its time goes to
    ``timings["base_occupancy"]``)."""
    scene, resolution = context.scene, context.resolution
    began = time.perf_counter()
    samples = context.stages.base_samples(resolution.base_grid, start, stats)
    timings["base_occupancy"] = time.perf_counter() - began
    if samples is None:
        return None
    evidence = {"stage_component_cells": len(samples.cells), **asdict(resolution)}
    return (certificates.check_stage_disks(scene, query, 1, samples.elbows, samples.elbow_uncertainty,
                                           evidence, "the elbows of the start's base component")
            or certificates.check_stage_disks(scene, query, 2, samples.tips, samples.tip_uncertainty,
                                              evidence, "the tips of link 2 over the start's base component"))


def stage(scene: Scene, query: Query, workspace, resolution: Resolution) -> Certificate | None:
    """Stage m: the goal's tolerance disk is farther than the remaining reach from every
    possible tip of link m (``certificates.check_stage``)."""
    return certificates.check_stage(scene, query, workspace, asdict(resolution))
