"""Adversarial attack on the planning core, the fast deterministic part of
test/adversarial/attack_core.py: every test fails on a wrong answer the generators find.

- the box-filtered exact touch test against the all-pairs test (bit for bit) and rational
  arithmetic on degenerate pairs, its broadcast shapes, and the compiled clearances it feeds;
- the planner's validity checker (SearchChecker) on starts beside long edges, against rational
  point-in-polygon (a free start called colliding is a wrong infeasible), and the reproducer
  checker_crossing/search_checker_crossing_2r.yaml;
- verify_trajectory's bounding-circle lower bounds against the independent checker and the
  exact-everywhere verification;
- deferred and eager updates with plans and replans against fresh planners, and replans of
  trajectories cut by a new obstacle, refereed.
"""
from __future__ import annotations

import collections

import numpy as np

from adversarial import attack_core  # noqa: E402


def _no_wrong(wrong, counts):
    assert not wrong, f"{len(wrong)} wrong: {wrong[:3]} (counts {dict(counts)})"


def test_box_filtered_touch_is_the_all_pairs_test_and_exact():
    counts = collections.Counter()
    wrong = attack_core.attack_touch(np.random.default_rng(31), 50_000, 600, counts)
    assert counts["touch_differs_from_all_pairs"] == 0 and counts["distance_differs"] == 0
    _no_wrong(wrong, counts)


def test_box_filtered_touch_takes_every_broadcast_shape():
    counts = collections.Counter()
    _no_wrong(attack_core.attack_broadcast(np.random.default_rng(32), counts), counts)


def test_compiled_clearances_equal_the_all_pairs_ones():
    counts = collections.Counter()
    _no_wrong(attack_core.attack_clearance_identity(np.random.default_rng(33), 25, counts), counts)


def test_validity_never_calls_a_free_start_colliding():
    counts = collections.Counter()
    _no_wrong(attack_core.attack_crossing(np.random.default_rng(34), 800, counts), counts)


def test_reproducer_search_checker_crossing():
    wrong, result = attack_core.repro_crossing()
    assert wrong is None, wrong


def test_verify_bounds_never_certify_a_colliding_motion():
    counts = collections.Counter()
    wrong = attack_core.attack_verify(np.random.default_rng(35), 30, counts, seconds=1.5)
    _no_wrong(wrong, counts)
    assert counts["verify_cases"] >= 20


def test_deferred_updates_plans_and_replans_agree_with_fresh_planners():
    counts = collections.Counter()
    wrong = attack_core.attack_updates(range(3000, 3003), counts, budget=0.4, steps=4)
    _no_wrong(wrong, counts)
    assert counts["update_deferred"] and counts["stage_comparisons"]


def test_replans_of_cut_trajectories_are_right():
    counts = collections.Counter()
    wrong = attack_core.attack_replan(range(3000, 3004), counts, budget=1.0)
    _no_wrong(wrong, counts)
