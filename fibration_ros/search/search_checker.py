"""The search's collision checker: ``verify.ArmChecker``'s clearances and motion checks through
the compiled loops of ``clearance_kernel``.

The search evaluates many small batches (an extension, a bisection round, a shortcut), where
numpy's per-call overhead costs more than the arithmetic. The kernel's touch test and inside
count are floating point (a point within ~1e-12 m of an edge can land on the wrong side, so a
free start can be called inside by the even-odd count), so only the search uses it, where either error costs time, never soundness: every returned trajectory is
verified by ``verify_trajectory`` with the reference checker, and the planner's validity
checks and certificates use the reference checker too.
"""
from __future__ import annotations

import math

import numpy as np

from fibration_ros.search import clearance_kernel
from fibration_ros.core.kinematics import chain_reach
from fibration_ros.core.scene import Scene
from fibration_ros.core.verify import MIN_INTERVAL, MIN_SWEEP, NEAR_END_SHARE, ArmChecker


class SearchChecker(ArmChecker):
    """Clearances are exact up to floating point at every distance (``exact_within`` is
    accepted for the interface: exact values are also the lower bounds it allows)."""

    def __init__(self, scene: Scene, safety_margin: float = 0.0, exact_within: float = math.inf):
        super().__init__(scene, safety_margin, exact_within)
        geometry = self.obstacles
        owner = geometry.edge_owner
        polygons = len(geometry.polygons)
        # polygon p's edges are edges[first_edge[p]:first_edge[p + 1]] (compiled in that order)
        self._first_edge = np.searchsorted(owner, np.arange(polygons + 1)).astype(np.int64)
        # the checker's geometry has no offset (verify._compiled), so these bound the polygons
        self._bounds = np.ascontiguousarray(np.column_stack([geometry.bound_centers, geometry.bound_radii])
                                            .reshape(polygons, 3), dtype=float)
        self._edges = np.ascontiguousarray(geometry.edges, dtype=float).reshape(-1, 4)
        self._circles = np.ascontiguousarray(np.column_stack([geometry.circle_centers, geometry.circle_radii])
                                             .reshape(-1, 3), dtype=float)
        self._reach = np.ascontiguousarray(chain_reach(self.lengths))
        # the kernel never sees inf: the far bound is finite, or larger than any clearance can be
        self._far = float(min(self.far_clearance, 1e300))

    def _obstacle_arrays(self) -> tuple:
        return self.lengths, self._edges, self._first_edge, self._bounds, self._circles, self._far, self.radius

    def link_clearances(self, q: np.ndarray) -> np.ndarray:
        q = np.ascontiguousarray(q, dtype=float).reshape(-1, len(self.lengths))
        self.link_checks += q.size
        return clearance_kernel.arm_clearances(q, *self._obstacle_arrays())

    def certify_motions(self, qa: np.ndarray, qb: np.ndarray, clear_a: np.ndarray | None = None,
                        clear_b: np.ndarray | None = None) -> np.ndarray:
        qa = np.ascontiguousarray(qa, dtype=float).reshape(-1, len(self.lengths))
        qb = np.ascontiguousarray(qb, dtype=float).reshape(-1, len(self.lengths))
        clear_a = self.link_clearances(qa) if clear_a is None else np.ascontiguousarray(clear_a, dtype=float)
        clear_b = self.link_clearances(qb) if clear_b is None else np.ascontiguousarray(clear_b, dtype=float)
        ok, evaluated = clearance_kernel.certify_motions(
            qa, qb, clear_a.reshape(qa.shape), clear_b.reshape(qb.shape), self._reach, *self._obstacle_arrays(),
            MIN_INTERVAL, NEAR_END_SHARE, MIN_SWEEP)
        self.link_checks += evaluated * len(self.lengths)
        return ok
