"""Repair: local replanning in joint space when the reduced-space search stalls.

The reduced space keeps one configuration per node, so the search can stall where the arm's body
must change shape first (a self-motion the node key cannot see). The repair grows a bidirectional
tree in T^n from every configuration the search already certified (its tree is reachable from
the start) towards collision-free goal configurations, connecting the two sides with certified
straight motions, RRT-Connect style. Batches of samples are extended and certified together.
Finally the path is shortcut: a waypoint is dropped whenever the motion that skips it certifies.
"""
from __future__ import annotations

import math
import time

import numpy as np

from .geometry import wrap_angle
from .verify import ArmChecker


class _Tree:
    def __init__(self, roots: np.ndarray, parents: np.ndarray | None = None):
        self.q = np.array(roots, dtype=float)
        self.parent = np.full(len(self.q), -1) if parents is None else np.array(parents)

    def add(self, q: np.ndarray, parents: np.ndarray) -> np.ndarray:
        first = len(self.q)
        self.q = np.vstack([self.q, q])
        self.parent = np.concatenate([self.parent, parents])
        return np.arange(first, len(self.q))

    def branch(self, node: int) -> list[np.ndarray]:
        """Configurations from the node back to its root."""
        path = []
        while node >= 0:
            path.append(self.q[node])
            node = self.parent[node]
        return path


class JointSpaceRepair:
    def __init__(self, checker: ArmChecker, rng: np.random.Generator, step: float = 2.0, batch: int = 16):
        self.checker = checker
        self.rng = rng
        # weights: moving joint i by d moves the arm by at most d * (chain length beyond joint i)
        self.weights = np.cumsum(checker.lengths[::-1])[::-1]
        # an extension's weighted joint motion is at most this many arm lengths: long motions
        # are cheap to certify when free and fail fast when not, and short steps crowd the tree
        # near the start (OMPL's corridor, constricted and horn chains: 0.4 took 1.4-1.8 s
        # median over 6 seeds, 2.0 takes 0.4-0.6 s)
        self.step = step * float(checker.lengths.sum())
        self.batch = batch

    def _distance(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        return np.abs(wrap_angle(b - a)) @ self.weights

    def _nearest(self, tree: _Tree, samples: np.ndarray) -> np.ndarray:
        distance = np.abs(wrap_angle(samples[:, None, :] - tree.q[None])) @ self.weights
        return np.argmin(distance, axis=1)

    def _extend(self, tree: _Tree, targets: np.ndarray) -> np.ndarray:
        """One certified step from each target's nearest node towards it; the new nodes."""
        near = self._nearest(tree, targets)
        delta = wrap_angle(targets - tree.q[near])
        scale = np.minimum(1.0, self.step / np.maximum(np.abs(delta) @ self.weights, 1e-12))
        new = tree.q[near] + delta * scale[:, None]
        ok = self.checker.certify_motions(tree.q[near], new)
        return tree.add(new[ok], near[ok]) if ok.any() else np.zeros(0, dtype=int)

    def run(self, start_tree: tuple[np.ndarray, np.ndarray], goals: np.ndarray, deadline: float):
        """A certified path from the start tree's root (index 0) to a goal, or None."""
        sides = [_Tree(*start_tree), _Tree(goals)]
        n = sides[0].q.shape[1]
        grow = 0
        while time.monotonic() < deadline:
            tree, other = sides[grow], sides[1 - grow]
            samples = self.rng.uniform(-math.pi, math.pi, (self.batch, n))
            added = self._extend(tree, samples)
            if len(added):
                # connect: straight motions from the new nodes to the nearest of the other side
                partner = self._nearest(other, tree.q[added])
                ends = tree.q[added] + wrap_angle(other.q[partner] - tree.q[added])
                joined = self.checker.certify_motions(tree.q[added], ends)
                if not joined.any():
                    # the other side grows towards them instead (RRT-Connect's pull)
                    self._extend(other, tree.q[added])
                if joined.any():
                    first = int(np.argmax(joined))
                    mine, theirs = int(added[first]), int(partner[first])
                    offset = ends[first] - other.q[theirs]   # a multiple of 2 pi per joint
                    # the start side keeps its angles; the goal side is shifted to meet it
                    if grow == 0:
                        return tree.branch(mine)[::-1] + [q + offset for q in other.branch(theirs)]
                    return other.branch(theirs)[::-1] + [q - offset for q in tree.branch(mine)]
            grow = 1 - grow
        return None

    def shortcut(self, path: list[np.ndarray]) -> list[np.ndarray]:
        """Greedy shortcutting: from each kept waypoint jump to the farthest one it certifies."""
        path = np.array(path)
        kept = [0]
        while kept[-1] < len(path) - 1:
            here = kept[-1]
            later = np.arange(here + 1, len(path))
            ok = self.checker.certify_motions(np.repeat(path[here][None], len(later), axis=0), path[later])
            kept.append(int(later[np.nonzero(ok)[0].max()]) if ok.any() else here + 1)
        return list(path[kept])
