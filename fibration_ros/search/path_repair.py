"""Path repair: after an obstacle change, keep what still holds of the previous path and bridge
only the section the change blocks.

A new obstacle dropped across a verified path usually blocks one short stretch of it: the
motions before it and after it are still collision-free. Planning from scratch pays again for
everything the previous plan found (the way round the other obstacles, onto the goal); here the
previous path is split at its blocked motions, its valid prefix becomes a chain on the start
side of the bidirectional search (``repair.JointSpaceRepair``, through ``AnswerSearch``) and its
valid suffix a chain on the goal side, so a bridge from any prefix point to any suffix point
gives a path (goal configurations join the goal side too, should the suffix not lead there).
The path is shortcut like any answer, and the caller verifies it as every answer is verified
(the densified path under continuous motion, the goal tolerance, the joint limits) before it is
returned. Nothing found within the budget: None, and the caller plans normally.

The split only chooses where to look: it may be checked against just the obstacles the previous
path was not planned among, and a wrong split costs time, never soundness (the verification
decides).
"""
from __future__ import annotations

import time

import numpy as np

from fibration_ros.search.answer_search import SHORTCUT_MIN_SECONDS, SHORTCUT_SHARE, AnswerSearch
from fibration_ros.core.kinematics import link_displacement_bounds, tip_surely_within
from fibration_ros.core.densify import densify
from fibration_ros.core.verify import ArmChecker
from fibration_ros.core.termination import TerminationCondition, never
from fibration_ros.core.work_clock import WorkClock

# the bridge's search gets at most this long (s) before the caller falls back to a full plan:
# a bridge that exists is found well within it, and a full plan costs several times more
# (docs/performance.md: path repair)
REPAIR_SECONDS = 0.25
# the previous path must start at the query's start: the same pose to this (rad, any joint)
SAME_START = 1e-9
# one-via bridges first: a waypoint near the blocked section (the configuration midway between
# its anchors plus normal noise of each spread, rad), a straight motion onto it from a kept point
# at most VIA_REACH points before the blocked motions and one from it onto a kept point at most
# that far after them; VIA_BATCH candidates per spread, certified together. A small obstacle
# across the path mostly needs the arm bent a little, which is far cheaper to certify than the
# tree's long extensions
VIA_SPREADS = (0.3, 0.6, 1.2, 0.6, 0.3)
VIA_BATCH = 16
VIA_REACH = 20
# consecutive motions whose directions differ by less than this are one straight motion
COLLINEAR = 1e-9


def corners(path: np.ndarray) -> np.ndarray:
    """The path without its interior points that lie on a straight motion (a timed trajectory
    samples its motions densely; shortcutting sees its corners only)."""
    if len(path) < 3:
        return path
    steps = np.diff(path, axis=0)
    lengths = np.linalg.norm(steps, axis=1)
    moving = lengths > 1e-12
    path, steps, lengths = path[np.r_[True, moving]], steps[moving], lengths[moving]
    if len(path) < 3:
        return path
    directions = steps / lengths[:, None]
    turn = np.linalg.norm(np.diff(directions, axis=0), axis=1) > COLLINEAR
    return path[np.r_[True, turn, True]]


def split_at_blocked(checker: ArmChecker, path: np.ndarray) -> tuple[int, int] | None:
    """(first, last): the first and last motions path[i] -> path[i + 1] that ``checker``'s
    clearances at their ends do not certify (one round of ``certify_motions``' test, no
    bisection: on a dense path that widens the blocked section by a point or so, and the split
    only steers the repair), last = len(path) - 1 when the end point collides; None when every
    motion is certified. So path[:first + 1] and path[last + 1:] are certified."""
    clearances = checker.link_clearances(path)
    clear = (clearances > 0).all(axis=1)
    bounds = link_displacement_bounds(checker.lengths, np.diff(path, axis=0))
    ok = np.append((clearances[:-1] + clearances[1:] > bounds).all(axis=1) & clear[:-1] & clear[1:],
                   clear[-1])   # the end point as a last "motion" of its own
    if ok.all():
        return None
    blocked = np.flatnonzero(~ok)
    return int(blocked[0]), int(blocked[-1])


def via_bridge(checker: ArmChecker, search: AnswerSearch, path: np.ndarray, first: int, last: int,
               deadline: float) -> list[np.ndarray] | None:
    """path[:a + 1] + [via] + path[b:] for the shortest certified one-via bridge from a kept
    point a <= first to a kept point b > last (see VIA_SPREADS), or None."""
    rng, space, end = search.rng, search.space, len(path) - 1
    along = np.concatenate([[0.0], np.cumsum(np.abs(np.diff(path, axis=0)).max(axis=1))])
    for spread in VIA_SPREADS:
        if not search.clock.before(deadline):
            break
        before = np.maximum(0, first - rng.integers(0, VIA_REACH, VIA_BATCH))
        after = np.minimum(end, last + 1 + rng.integers(0, VIA_REACH, VIA_BATCH))
        # inside the limits, so the motions onto and off it stay inside (the box is convex)
        via = space.clip(path[(before + after) // 2] + rng.normal(0.0, spread, (VIA_BATCH, path.shape[1])))
        ok = (checker.link_clearances(via) > 0).all(axis=1)
        ok[ok] = checker.certify_motions(path[before[ok]], via[ok])
        ok[ok] = checker.certify_motions(via[ok], path[after[ok]])
        if ok.any():
            length = (along[before] + np.abs(via - path[before]).max(axis=1)
                      + np.abs(path[after] - via).max(axis=1) + along[end] - along[after])
            best = np.flatnonzero(ok)[np.argmin(length[ok])]
            return list(path[:before[best] + 1]) + [via[best]] + list(path[after[best]:])
    return None


def bridge(search: AnswerSearch, split_checker: ArmChecker, previous, max_joint_step: float,
           deadline: float) -> tuple[list[np.ndarray] | None, dict]:
    """A path from the search's start to its goal through the previous path's valid prefix and
    suffix (by ``split_checker``) and a bridge the search certifies, or None by ``deadline``;
    and what was done. ``previous``: a path (T x n) from the start's pose to the goal."""
    start, space = search.start, search.space
    path = np.asarray(previous, dtype=float)
    if path.ndim != 2 or path.shape[1] != len(start) or not len(path) or not np.isfinite(path).all():
        return None, {"outcome": "no previous path of this arm"}
    if np.abs(space.delta(path[0], start)).max() > SAME_START:
        return None, {"outcome": "the previous path does not begin at the start"}
    # the same poses from the start's angles: whole turns on continuous joints, nothing on
    # limited ones (their difference is within SAME_START)
    path = densify(path + (start - path[0]), max_joint_step)
    path[0] = start
    split = split_at_blocked(split_checker, path)
    if split is None:
        return list(corners(path)), {"outcome": "the previous path is not blocked", "points": len(path)}
    first, last = split
    prefix = path[:first + 1]
    reaches_goal = bool(tip_surely_within(search.arm.link_lengths, path[-1], search.goal, search.tolerance))
    # a suffix that does not end on the goal cannot end a path: goal configurations only then
    suffix = path[last + 1:] if reaches_goal else path[:0]
    tree = search.repair
    if len(prefix) > 1:
        # a chain hung on the start (node 0): each point's parent is the one before it
        tree.add_start_nodes(prefix[1:], np.arange(-1, len(prefix) - 2))
    done = {"points": len(path), "kept_prefix": len(prefix), "kept_suffix": len(suffix),
            "blocked_motions": [first, last]}
    if len(suffix):
        found = via_bridge(search.checker, search, path, first, last, deadline)
        if found is not None:
            return found, {**done, "outcome": "bridged by one waypoint"}
        # a chain rooted at the path's end: each point's parent is the one after it, so a
        # bridge onto any of them goes on along the old path to the goal
        goal_side = tree.sides[1]
        goal_side.add(suffix, np.append(np.arange(goal_side.size + 1, goal_side.size + len(suffix)), -1))
        # the chains alone first: goal configurations cost a draw, and the suffix leads there
        now = search.clock.now()
        found = tree.grow(now + 0.5 * (deadline - now))
        if found is not None:
            return found, {**done, "outcome": "bridged by the tree"}
    found = search.grow(deadline)
    return found, {**done, "outcome": "bridged by the tree" if found is not None else "no bridge in the time given"}


def repair(query, previous, split_checker: ArmChecker, search_checker: ArmChecker, heuristics: dict,
           answer, max_joint_step: float, seconds: float, seed: int = 0,
           wall_seconds: float | None = None,
           terminate: TerminationCondition = never) -> tuple[object | None, dict]:
    """The verified answer through a repaired previous path (``answer(path, timings)``: the
    planner's verification, a PlanResult or None), or None within about ``seconds``; and what
    was done (for the result's stats, or the fallback's)."""
    began = time.perf_counter()
    # the repair's steps are scheduled on its work clock (the same previous path, obstacles and
    # seed give the same repair), within ``seconds`` (``wall_seconds`` when given) of the wall
    # clock too
    clock = WorkClock(seconds if wall_seconds is None else wall_seconds, terminate)
    deadline = seconds
    start = np.asarray(query.start, dtype=float)
    search = AnswerSearch(search_checker, query.goal, query.goal_tolerance, start, seed=seed,
                          heuristics=heuristics, clock=clock)
    path, done = bridge(search, split_checker, previous, max_joint_step, deadline)
    timings = {"repair": time.perf_counter() - began}
    if path is None:
        return None, done
    shortcut_began = time.perf_counter()
    path = corners(np.asarray(path))
    if len(search.sampler.found):
        path = np.asarray(search.retarget(list(path)))
    if len(path) > 2:
        path = search.repair.shortcut(list(path), clock.now() + max(
            SHORTCUT_MIN_SECONDS, SHORTCUT_SHARE * clock.now()))
    timings["shortcut"] = time.perf_counter() - shortcut_began
    result = answer(path, timings)
    if result is None:
        return None, {**done, "outcome": "the repaired path failed final verification"}
    timings["total"] = time.perf_counter() - began
    result.stats = {"time_s": timings, "repair": done, "search": search.summary()}
    return result, done
