"""Shortcutting: a path of certified motions made shorter, every new motion certified.

Greedy vertex shortcutting, rounds of random partial shortcuts certified in batches, and corner
relaxation when a round finds none (OMPL's path simplifier does the same three things). Length
is the sum over motions of the largest joint change.
"""
from __future__ import annotations

import math

import numpy as np

from fibration_ros.core.joint_space import JointSpace
from fibration_ros.core.verify import ArmChecker
from fibration_ros.core.work_clock import WorkClock

# partial shortcutting: rounds of this many random pairs certified together, stopping after
# IDLE_ROUNDS rounds in a row that saved less than MIN_ROUND_SAVING of the length
SHORTCUT_ROUNDS = 30
SHORTCUT_PAIRS = 24
IDLE_ROUNDS = 3
MIN_ROUND_SAVING = 0.002
SHORTCUT_RANGE = 0.5


def _length(path: np.ndarray) -> float:
    """Sum over motions of the largest joint change."""
    return float(np.abs(np.diff(path, axis=0)).max(axis=1).sum())


class PathShortcutter:
    """Shortens a path of certified motions; every motion of the result is certified by the
    checker, the path ends where it ended, and limited joints stay inside their limits.
    Deadlines are on ``clock`` (see work_clock)."""

    def __init__(self, checker: ArmChecker, rng: np.random.Generator, space: JointSpace | None = None,
                 clock: WorkClock | None = None):
        self.checker = checker
        self.rng = rng
        self.space = space or JointSpace(checker.scene.arm)
        self.clock = clock or WorkClock()

    def shortcut(self, path: list[np.ndarray], deadline: float | None = None, rounds: int = SHORTCUT_ROUNDS,
                 batch: int = SHORTCUT_PAIRS) -> list[np.ndarray]:
        """Greedy vertex shortcutting (from each kept waypoint jump to the farthest one it
        certifies), then rounds of random partial shortcuts between points on the path's
        motions: each round certifies a batch of them together and applies every certified one
        that does not overlap a better one, so a round shortens the path in many places at
        once; when a round finds none, corners are relaxed towards their neighbours' middle.
        It stops once IDLE_ROUNDS rounds in a row saved less than MIN_ROUND_SAVING of the
        length (or at the deadline), and ends with a last greedy pass. Length: the sum over
        motions of the largest joint change. A shortcut turns continuous joints the short way
        round and shifts the rest of the path by the whole turns it saves (the same poses);
        limited joints move by plain differences between points inside the box, so they stay
        inside."""
        deadline = math.inf if deadline is None else deadline
        path = self._drop_vertices(np.array(path, dtype=float), deadline)
        idle = 0
        for _ in range(rounds):
            if len(path) < 3 or idle >= IDLE_ROUNDS or not self.clock.before(deadline):
                break
            before = _length(path)
            shorter = self._partial_shortcuts(path, batch)
            if shorter is path:
                shorter = self._relax_vertices(path, batch)
            idle = idle + 1 if before - _length(shorter) < MIN_ROUND_SAVING * before else 0
            path = shorter
        return list(self._drop_vertices(path, deadline))

    def _drop_vertices(self, path: np.ndarray, deadline: float = math.inf) -> np.ndarray:
        path = path.copy()
        kept = [0]
        while kept[-1] < len(path) - 1:
            here = kept[-1]
            if not self.clock.before(deadline):   # out of time: the rest stays as it is
                kept.extend(range(here + 1, len(path)))
                break
            later = np.arange(here + 1, len(path))
            ends = self.space.toward(path[here], path[later])
            ok = self.checker.certify_motions(np.repeat(path[here][None], len(later), axis=0), ends)
            if not ok.any():
                kept.append(here + 1)
                continue
            jump = int(np.nonzero(ok)[0].max())
            # the rest of the path follows the jump's copy (whole turns on continuous joints)
            path[later[jump]:] += ends[jump] - path[later[jump]]
            kept.append(int(later[jump]))
        return path[kept]

    def _partial_shortcuts(self, path: np.ndarray, batch: int) -> np.ndarray:
        """One round of random partial shortcuts: all certified, non-overlapping ones applied."""
        along = np.concatenate([[0.0], np.cumsum(np.abs(np.diff(path, axis=0)).max(axis=1))])
        total = along[-1]
        if total <= 0:
            return path
        # the second point within SHORTCUT_RANGE of the length from the first (OMPL's
        # shortcutPath does the same): local pairs overlap less, so more of them apply together
        first = self.rng.uniform(0.0, total, batch)
        second = np.clip(first + self.rng.uniform(-SHORTCUT_RANGE, SHORTCUT_RANGE, batch) * total, 0.0, total)
        pairs = np.sort(np.stack([first, second], axis=1), axis=1)
        (qa, ia), (qb, ib) = (self._point_at(path, along, pairs[:, k]) for k in (0, 1))
        # the short way round on continuous joints: this unwinds whole turns the trees made
        turns = self.space.toward(qa, qb) - qb
        qb = qb + turns
        # on one motion a shortcut saves nothing
        saving = np.where(ib > ia, (pairs[:, 1] - pairs[:, 0]) - np.abs(qb - qa).max(axis=1), 0.0)
        order = np.argsort(-saving)
        order = order[saving[order] > 1e-6]
        if not len(order):
            return path
        ok = self.checker.certify_motions(qa[order], qb[order])
        chosen = []   # certified, by decreasing saving, each on motions no better one touches
        for k in order[ok]:
            if all(ib[k] < ia[j] or ia[k] > ib[j] for j in chosen):
                chosen.append(k)
        if not chosen:
            return path
        pieces, offset, resume = [], np.zeros(path.shape[1]), 0
        for k in sorted(chosen, key=lambda j: ia[j]):
            # waypoints up to the shortcut's start, then its two ends; later points follow the
            # whole turns the shortcuts saved so far
            pieces += [path[resume:ia[k] + 1] + offset, (qa[k] + offset)[None], (qb[k] + offset)[None]]
            offset = offset + turns[k]
            resume = ib[k] + 1
        pieces.append(path[resume:] + offset)
        return np.vstack(pieces)

    def _relax_vertices(self, path: np.ndarray, batch: int) -> np.ndarray:
        """Move interior waypoints towards the middle of their neighbours (plus noise): the
        certified proposals that save the most length win, no two on neighbouring waypoints.
        Shortcuts alone keep a path's corners; this pulls them in (OMPL's simplifier smooths
        for the same reason)."""
        inner = np.arange(1, len(path) - 1)
        if not len(inner):
            return path
        vertex = inner[self.rng.integers(0, len(inner), batch)]
        before, here, after = path[vertex - 1], path[vertex], path[vertex + 1]
        pull = self.rng.uniform(0.2, 1.0, (batch, 1))
        proposal = here + pull * (0.5 * (before + after) - here)
        proposal += self.rng.normal(0.0, 0.05, proposal.shape) * np.abs(after - before).max(axis=1, keepdims=True)
        proposal = self.space.clip(proposal)
        def cost(q):
            return np.abs(q - before).max(axis=1) + np.abs(after - q).max(axis=1)
        saving = cost(here) - cost(proposal)
        order = np.argsort(-saving)
        order = order[saving[order] > 1e-6]
        if not len(order):
            return path
        ok = self.checker.certify_motions(np.vstack([before[order], proposal[order]]),
                                          np.vstack([proposal[order], after[order]]))
        ok = ok[:len(order)] & ok[len(order):]
        relaxed, moved = path.copy(), set()
        # each certified proposal by decreasing saving whose waypoint and neighbours stay put
        # (its two motions were certified against them)
        for k in order[ok]:
            if not moved & {vertex[k] - 1, vertex[k], vertex[k] + 1}:
                relaxed[vertex[k]] = proposal[k]
                moved.add(vertex[k])
        return relaxed if moved else path

    @staticmethod
    def _point_at(path: np.ndarray, along: np.ndarray, s: np.ndarray):
        """Points at path length s, and the index of the motion each lies on."""
        index = np.clip(np.searchsorted(along, s, side="right") - 1, 0, len(path) - 2)
        span = along[index + 1] - along[index]
        fraction = np.where(span > 0, (s - along[index]) / np.where(span > 0, span, 1.0), 0.0)
        return path[index] + fraction[:, None] * (path[index + 1] - path[index]), index
