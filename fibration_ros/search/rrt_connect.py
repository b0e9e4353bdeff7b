"""RRT-Connect: a bidirectional tree search in joint space, resumable in slices.

It is the planner's first search (a short slice right after the direct motion) and the one that
keeps running between the stage lifts and after them, so whichever answer is cheaper comes first.
The start side holds the start (and later everything the reduced-space A* certified: reachable
from the start); the goal side's roots are goal configurations, and new roots join it while the
search runs. The two sides are connected by certified straight motions, RRT-Connect style, and
batches of samples are extended and certified together. Every motion follows
``JointSpace.delta`` (limited joints are never wrapped) and every sample lies in the limit box,
so the whole tree stays inside the limits. The path it finds is shortened by
``shortcut.PathShortcutter``.
"""
from __future__ import annotations

import numpy as np

from fibration_ros.core.joint_space import JointSpace
from fibration_ros.core.verify import ArmChecker
from fibration_ros.core.work_clock import NEAREST_SECONDS, WorkClock
from fibration_ros.search.shortcut import SHORTCUT_PAIRS, SHORTCUT_ROUNDS, PathShortcutter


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


class BidirectionalTree:
    """RRT-Connect between the start side and the goal roots, in slices: ``grow`` returns a
    path of certified straight motions from the start (node 0) to a goal root, or None at the
    deadline (on ``clock``: see work_clock) with both trees kept for the next slice. Every node
    lies inside the joint limits."""

    def __init__(self, checker: ArmChecker, rng: np.random.Generator, step: float = 2.0, batch: int = 16,
                 space: JointSpace | None = None, clock: WorkClock | None = None):
        self.checker = checker
        self.rng = rng
        self.clock = clock or WorkClock()
        self.space = space or JointSpace(checker.scene.arm)
        # weights: moving joint i by d moves the arm by at most d * (chain length beyond joint i)
        self.weights = np.cumsum(checker.lengths[::-1])[::-1]
        # an extension's weighted joint motion is at most this many arm lengths: long motions
        # are cheap to certify when free and fail fast when not, and short steps crowd the tree
        # near the start (docs/performance.md: the tree's step)
        self.step = step * float(checker.lengths.sum())
        self.batch = batch
        n = len(checker.lengths)
        self.sides = [_Tree(n), _Tree(n)]
        self._grow = 0
        self.rounds = 0
        self.shortcutter = PathShortcutter(checker, rng, self.space, self.clock)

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

    def add_goal_chain(self, chain: np.ndarray) -> None:
        """A goal root (``chain[0]``) with a chain of configurations hanging from it, each the
        child of the one before (certified motions: ``goal_approach``)."""
        if len(chain):
            tree = self.sides[1]
            first = tree.size
            tree.add(np.asarray(chain, dtype=float), np.concatenate([[-1], first + np.arange(len(chain) - 1)]))

    @property
    def start_nodes(self) -> np.ndarray:
        return self.sides[0].q

    def _distance(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        return np.abs(self.space.delta(a, b)) @ self.weights

    def _nearest(self, tree: _Tree, samples: np.ndarray) -> np.ndarray:
        self.clock.charge(NEAREST_SECONDS * tree.q.size * len(samples))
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
        while self.clock.before(deadline):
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

    def shortcut(self, path: list[np.ndarray], deadline: float | None = None, rounds: int = SHORTCUT_ROUNDS,
                 batch: int = SHORTCUT_PAIRS) -> list[np.ndarray]:
        """The path shortened by ``PathShortcutter.shortcut`` (same checker, generator, space)."""
        return self.shortcutter.shortcut(path, deadline, rounds, batch)
