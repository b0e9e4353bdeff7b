"""The stages' long steps are bounded: one stopped by its termination condition
(core/termination) leaves nothing half-built (a stopped row computation keeps whole rows only
and finishes as a fresh build would, a stopped lift is not kept, a stopped verification raises
instead of answering), and a change of many obstacles, or of many vertices, starts the cache
again instead of updating it obstacle by obstacle."""
from __future__ import annotations

import numpy as np
import pytest

from benchmarks.dense_inputs import random_outlines
from fibration_ros.core.resolution import Resolution
from fibration_ros.core.scene import Arm, Scene, circle_obstacle
from fibration_ros.core.termination import Terminated
from fibration_ros.core.verify import ArmChecker, verify_trajectory
from fibration_ros.planner import FibrationPlanner
from fibration_ros.stages.chain import StageCache
from fibration_ros.stages.incremental import BlockedRows
from fibration_ros.stages.refinement import SparseRows
from fibration_ros.stages.workspace import Lattice


def test_stopped_rows_keep_what_was_finished_and_finish_as_a_fresh_build():
    rng = np.random.default_rng(7)
    obstacles = tuple(random_outlines(rng, 3, (1000, 2000)))
    pivots = rng.uniform(-3, 3, (3000, 2))
    rows = BlockedRows(pivots, 0.8, 64, -0.01, arc_margin=1e-9)
    with pytest.raises(Terminated):
        rows.rows(obstacles, np.arange(len(pivots)), lambda: bool(rows.known.any()))   # after one chunk
    assert 0 < rows.known.sum() < len(pivots)   # the chunks done before the stop are kept
    fresh = BlockedRows(pivots, 0.8, 64, -0.01, arc_margin=1e-9)
    np.testing.assert_array_equal(rows.rows(obstacles, np.arange(len(pivots))),
                                  fresh.rows(obstacles, np.arange(len(pivots))))


def test_stopped_refined_rows_keep_what_was_finished_and_finish_as_a_fresh_build():
    """A refinement pass's sparse rows stop between chunks as the lifts' rows do."""
    rng = np.random.default_rng(9)
    obstacles = tuple(random_outlines(rng, 3, (1000, 2000)))
    lattice = Lattice(0.05, 3.2)   # 128 x 128 cells
    cells = np.unique(rng.integers(0, 128 * 128, 3000))
    rows = SparseRows(lattice, 128, 0.8, 64, -0.01, 1e-9)
    with pytest.raises(Terminated):
        rows.rows(obstacles, cells, lambda: rows.computed_rows > 0)   # after one chunk
    assert 0 < len(rows.keys) < len(cells)   # the chunks done before the stop are kept
    fresh = SparseRows(lattice, 128, 0.8, 64, -0.01, 1e-9)
    np.testing.assert_array_equal(rows.rows(obstacles, cells), fresh.rows(obstacles, cells))


def test_a_stopped_lift_or_verification_is_neither_kept_nor_an_answer():
    rng = np.random.default_rng(8)
    scene = Scene(Arm((1.0, 1.0, 0.8, 0.6)), tuple(random_outlines(rng, 4, (1000, 3000), hole=False)))
    start = np.array([0.5, 0.6, 0.5, 0.4])
    stages = StageCache(scene)
    work = {"time_s": {}, "stage_link_checks": 0}
    chain = stages.chain(Resolution(), start, work)
    with pytest.raises(Terminated):
        chain.get(3, work, lambda: True)
    assert chain.built == 2   # no half-built R_3R
    built = chain.get(4, work)
    fresh = StageCache(scene).chain(Resolution(), start, {"time_s": {}, "stage_link_checks": 0})
    again = fresh.get(4, {"time_s": {}, "stage_link_checks": 0})
    np.testing.assert_array_equal(built.mask, again.mask)
    path = np.linspace(start, start + 0.3, 40)
    with pytest.raises(Terminated):
        verify_trajectory(scene, path, lambda: True)
    assert verify_trajectory(scene, path).ok == ArmChecker(scene).certify_motions(path[:-1], path[1:]).all()


def test_a_change_of_many_obstacles_starts_the_stages_again():
    """Replacing a few hundred circles is not updated row by row (each changed obstacle a pass
    over the rows): the cache starts again, and its next stages are a fresh planner's."""
    arm = Arm((1.0, 1.0, 0.8))

    def circles(seed):
        centres = np.random.default_rng(seed).uniform(-2.5, 2.5, (300, 2))
        return tuple(circle_obstacle(c.tolist(), 0.02) for c in centres if np.linalg.norm(c) > 0.3)
    start = np.array([0.5, 0.6, 0.5])
    planner = FibrationPlanner(Scene(arm, circles(1)))
    planner.stage_workspaces(start)
    touched = planner.update_obstacles(circles(2))
    assert touched["started_again"] and touched["stages_dropped"] >= 1 and touched["rows_touched"] == 0
    fresh = FibrationPlanner(Scene(arm, circles(2)))
    for ours, theirs in zip(planner.stage_workspaces(start), fresh.stage_workspaces(start)):
        np.testing.assert_array_equal(ours.mask, theirs.mask)
    few = planner.update_obstacles(circles(2)[:-3])
    assert "started_again" not in few and few["removed"] == 3


def test_a_change_of_few_dense_outlines_starts_the_stages_again():
    """Three outlines of 4,096 vertices replaced by three others: few obstacles, but more
    vertices than an update row by row is worth (it is paid before the next plan, outside its
    deadline); one outline added beside them is still an update."""
    from fibration_ros.core.scene import polygon_obstacle
    from benchmarks.dense_inputs import outline

    arm = Arm((1.0, 1.0, 0.8))

    def outlines(seed):
        rng = np.random.default_rng(seed)
        return tuple(polygon_obstacle(outline((1.8 * np.cos(a), 1.8 * np.sin(a)), 0.2, 4096, rng))
                     for a in rng.uniform(0.5, 5.5, 3))
    start = np.array([0.0, 0.0, 0.0])
    planner = FibrationPlanner(Scene(arm, outlines(1)), Resolution(base_grid=128))
    planner.stage_workspaces(start)
    touched = planner.update_obstacles(outlines(2))
    assert touched["started_again"] and touched["rows_touched"] == 0
    fresh = FibrationPlanner(Scene(arm, outlines(2)), Resolution(base_grid=128))
    for ours, theirs in zip(planner.stage_workspaces(start), fresh.stage_workspaces(start)):
        np.testing.assert_array_equal(ours.mask, theirs.mask)
    small = polygon_obstacle(((-0.1, -2.5), (0.1, -2.5), (0.0, -2.3)))
    assert "started_again" not in planner.update_obstacles(outlines(2) + (small,))
