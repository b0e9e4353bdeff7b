"""The search's compiled clearance measures a polygon's edges in runs, skipping those that can
lower neither the distance nor flip the inside count: on dense outlines the clearances, motion
verdicts and evaluation counts are bit for bit those of every edge (one run per polygon)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from benchmarks.dense_inputs import random_outlines
from fibration_ros.core.scene import Arm, Scene


def test_kernel_runs_of_edges_give_the_clearances_of_every_edge():
    """The compiled clearance skips runs of edges: bit for bit what measuring every edge gives
    (one run per polygon), clearances and motion verdicts, on dense outlines."""
    from fibration_ros.search import search_checker as searching
    from fibration_ros.search.search_checker import MIN_INTERVAL, MIN_SWEEP, NEAR_END_SHARE, SearchChecker
    kernel = pytest.importorskip("fibration_ros.search.clearance_kernel")
    rng = np.random.default_rng(6)
    scene = Scene(Arm((1.0, 0.9, 0.7, 0.5)), tuple(random_outlines(rng, 4, (500, 3000))))
    checker = SearchChecker(scene)
    arrays = checker._obstacle_arrays()
    whole = arrays[:7] + searching.edge_chunks(checker._edges, checker._first_edge, run=10 ** 9)
    assert len(arrays[8]) > 4 * len(whole[8])   # many runs against one per polygon
    qa = rng.uniform(-math.pi, math.pi, (400, 4))
    qb = qa + rng.uniform(-0.5, 0.5, qa.shape)
    tally = np.zeros(1, dtype=np.int64)
    ca = kernel.arm_clearances(qa, *arrays, tally)
    cb = kernel.arm_clearances(qb, *arrays, tally)
    np.testing.assert_array_equal(ca, kernel.arm_clearances(qa, *whole, tally))
    tail = (MIN_INTERVAL, NEAR_END_SHARE, MIN_SWEEP)
    ok, evaluated = kernel.certify_motions(qa, qb, ca, cb, checker._reach, *arrays, *tail, tally)
    ok_whole, evaluated_whole = kernel.certify_motions(qa, qb, ca, cb, checker._reach, *whole, *tail, tally)
    np.testing.assert_array_equal(ok, ok_whole)
    assert evaluated == evaluated_whole and ok.any() and not ok.all()
