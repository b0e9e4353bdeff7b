"""Repair: a bidirectional tree search in joint space, resumable in slices.

It is the planner's first search (a short slice right after the direct motion) and the one that
keeps running between the stage lifts and after them, so whichever answer is cheaper comes first.
The start side holds the start (and later everything the reduced-space A* certified: reachable
from the start); the goal side's roots are goal configurations, and new roots join it while the
search runs. The two sides are connected by certified straight motions, RRT-Connect style, and
batches of samples are extended and certified together. Every motion follows
``JointSpace.delta`` (limited joints are never wrapped) and every sample lies in the limit box,
so the whole tree stays inside the limits. Finally the path is shortcut.
"""
from __future__ import annotations

import math
import time

import numpy as np

from fibration_ros.core.joint_space import JointSpace
from fibration_ros.core.verify import ArmChecker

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


class _Tree:
    """Configurations, parent indices and link clearances (NaN until first needed) in arrays
    that grow by doubling."""

    def __init__(self, n: int):
        self._q = np.zeros((64, n))
        self._parent = np.full(64, -1)
        self._clearance = np.full((64, n), np.nan)
        self.size = 0

    @property
    def q(self) -> np.ndarray:
        return self._q[:self.size]

    @property
    def parent(self) -> np.ndarray:
        return self._parent[:self.size]

    def add(self, q: np.ndarray, parents: np.ndarray, clearance: np.ndarray | None = None) -> np.ndarray:
        count = len(q)
        while self.size + count > len(self._q):
            self._q = np.vstack([self._q, np.zeros_like(self._q)])
            self._parent = np.concatenate([self._parent, np.full(len(self._parent), -1)])
            self._clearance = np.vstack([self._clearance, np.full_like(self._clearance, np.nan)])
        self._q[self.size:self.size + count] = q
        self._parent[self.size:self.size + count] = parents
        self._clearance[self.size:self.size + count] = np.nan if clearance is None else clearance
        self.size += count
        return np.arange(self.size - count, self.size)

    def clearances(self, nodes: np.ndarray, checker: ArmChecker) -> np.ndarray:
        """The nodes' link clearances, evaluated once per node."""
        missing = np.unique(nodes[np.isnan(self._clearance[nodes, 0])])
        if len(missing):
            self._clearance[missing] = checker.link_clearances(self._q[missing])
        return self._clearance[nodes]

    def branch(self, node: int) -> list[np.ndarray]:
        """Configurations from the node back to its root."""
        path = []
        while node >= 0:
            path.append(self._q[node].copy())
            node = self._parent[node]
        return path


class JointSpaceRepair:
    def __init__(self, checker: ArmChecker, rng: np.random.Generator, step: float = 2.0, batch: int = 16,
                 space: JointSpace | None = None):
        self.checker = checker
        self.rng = rng
        self.space = space or JointSpace(checker.scene.arm)
        # weights: moving joint i by d moves the arm by at most d * (chain length beyond joint i)
        self.weights = np.cumsum(checker.lengths[::-1])[::-1]
        # an extension's weighted joint motion is at most this many arm lengths: long motions
        # are cheap to certify when free and fail fast when not, and short steps crowd the tree
        # near the start (OMPL's corridor, constricted and horn chains: 0.4 took 1.4-1.8 s
        # median over 6 seeds, 2.0 takes 0.4-0.6 s)
        self.step = step * float(checker.lengths.sum())
        self.batch = batch
        n = len(checker.lengths)
        self.sides = [_Tree(n), _Tree(n)]
        self._grow = 0
        self.rounds = 0

    # ---- the trees ------------------------------------------------------------------------------
    def add_start_nodes(self, q: np.ndarray, parents: np.ndarray | None = None) -> None:
        """Configurations reachable from the start, ``parents`` indexing into ``q``. The first
        call's roots (-1) are the start; later calls (the A* tree, rooted at the start too)
        hang their roots on the start, node 0."""
        tree = self.sides[0]
        offset = tree.size
        q = np.asarray(q, dtype=float).reshape(-1, tree.q.shape[1])
        if parents is None:
            parents = np.full(len(q), -1) if offset == 0 else np.zeros(len(q), dtype=int)
        parents = np.where(np.asarray(parents) >= 0, np.asarray(parents) + offset, -1 if offset == 0 else 0)
        tree.add(q, parents)

    def add_goals(self, goals: np.ndarray) -> None:
        """New roots of the goal side (collision-free goal configurations inside the limits)."""
        if len(goals):
            self.sides[1].add(np.asarray(goals, dtype=float), np.full(len(goals), -1))

    @property
    def start_nodes(self) -> np.ndarray:
        return self.sides[0].q

    def _distance(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        return np.abs(self.space.delta(a, b)) @ self.weights

    def _nearest(self, tree: _Tree, samples: np.ndarray) -> np.ndarray:
        distance = np.abs(self.space.delta(tree.q[None], samples[:, None, :])) @ self.weights
        return np.argmin(distance, axis=1)

    def _extend(self, tree: _Tree, targets: np.ndarray) -> np.ndarray:
        """One certified step from each target's nearest node towards it; the new nodes (with
        their clearances, so no node is evaluated twice)."""
        near = self._nearest(tree, targets)
        origin = tree.q[near]
        delta = self.space.delta(origin, targets)
        scale = np.minimum(1.0, self.step / np.maximum(np.abs(delta) @ self.weights, 1e-12))
        new = origin + delta * scale[:, None]
        clear_new = self.checker.link_clearances(new)
        ok = self.checker.certify_motions(origin, new, tree.clearances(near, self.checker), clear_new)
        return tree.add(new[ok], near[ok], clear_new[ok]) if ok.any() else np.zeros(0, dtype=int)

    # ---- the search ----------------------------------------------------------------------------
    def grow(self, deadline: float) -> list[np.ndarray] | None:
        """Grow both sides until they connect (a certified path from the start, index 0, to a
        goal root) or the deadline passes (None; the trees are kept for the next slice)."""
        sides = self.sides
        if not sides[0].size:
            return None
        while time.monotonic() < deadline:
            self.rounds += 1
            if not sides[1].size:
                self._grow = 0
                self._extend(sides[0], self.space.sample(self.rng, self.batch))
                continue
            tree, other = sides[self._grow], sides[1 - self._grow]
            added = self._extend(tree, self.space.sample(self.rng, self.batch))
            if len(added):
                # connect: straight motions from the new nodes to the nearest of the other side
                partner = self._nearest(other, tree.q[added])
                ends = self.space.toward(tree.q[added], other.q[partner])
                joined = self.checker.certify_motions(tree.q[added], ends)
                if not joined.any():
                    # the other side grows towards them instead (RRT-Connect's pull)
                    self._extend(other, tree.q[added])
                else:
                    first = int(np.argmax(joined))
                    mine, theirs = int(added[first]), int(partner[first])
                    # a multiple of 2 pi on continuous joints, 0 on limited ones
                    offset = ends[first] - other.q[theirs]
                    # the start side keeps its angles; the goal side is shifted to meet it
                    if self._grow == 0:
                        return tree.branch(mine)[::-1] + [q + offset for q in other.branch(theirs)]
                    return other.branch(theirs)[::-1] + [q - offset for q in tree.branch(mine)]
            self._grow = 1 - self._grow
        return None

    def run(self, start_tree: tuple[np.ndarray, np.ndarray | None], goals: np.ndarray, deadline: float):
        """A certified path from the start tree's root (index 0) to a goal, or None."""
        self.add_start_nodes(*start_tree)
        self.add_goals(goals)
        return self.grow(deadline)

    # ---- shortcutting --------------------------------------------------------------------------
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
            if len(path) < 3 or idle >= IDLE_ROUNDS or time.monotonic() > deadline:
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
            if time.monotonic() > deadline:   # out of time: the rest stays as it is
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
