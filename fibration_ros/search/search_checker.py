"""The search's collision checker: ``verify.ArmChecker``'s clearances and motion checks through
the compiled loops of ``clearance_kernel``.

The search evaluates many small batches (an extension, a bisection round, a shortcut), where
numpy's per-call overhead costs more than the arithmetic. The kernel's touch test and inside
count are floating point (a point within ~1e-12 m of an edge can land on the wrong side, so a
free start can be called inside by the even-odd count), so only the search uses it, where
either error costs time, never soundness: every returned trajectory is verified by
``verify_trajectory`` with the reference checker, and the planner's validity checks and
certificates use the reference checker too.

Preparing the kernels (loading them from numba's cache, or compiling them: seconds on a first
run) is a cost of the process, not of a plan: ``prepare`` does it once, and the planner calls it
before a plan's clock starts. Where numba cannot be imported, the search uses the reference
checker (``verify.ArmChecker``): the same answers, slower, and ``prepare`` says so once.
"""
from __future__ import annotations

import logging
import math
import threading
import time
import weakref
from dataclasses import dataclass

import numpy as np

from fibration_ros.core.kinematics import chain_reach
from fibration_ros.core.scene import Scene
from fibration_ros.core.verify import MIN_INTERVAL, MIN_SWEEP, NEAR_END_SHARE, ArmChecker

try:
    from . import clearance_kernel
    _UNAVAILABLE = None
except ImportError as error:   # no numba (or llvmlite) for this platform or numpy
    clearance_kernel, _UNAVAILABLE = None, error


@dataclass(frozen=True)
class Preparation:
    """How this process's search checks were prepared (once per process)."""
    compiled: bool       # the numba kernels are in use; False: the reference (numpy) checker
    seconds: float       # what preparing took
    cache: str           # "loaded", "compiled and cached", "compiled, not cached" or "none"
    cache_dir: str | None

    def describe(self) -> str:
        if not self.compiled:
            return (f"search checks: numpy reference checker (numba unavailable: {_UNAVAILABLE}); "
                    "answers are the same, searches slower")
        where = f" in {self.cache_dir}" if self.cache_dir else " (no writable cache directory)"
        return f"search kernels {self.cache}{where} in {self.seconds:.2f} s"


# the kernel's runs of edges of each compiled obstacle set (``edge_chunks``), kept while it lives
_CHUNKS: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()
# edges per run: a link measures the runs near it (and those its inside count crosses), not
# every edge of a polygon near it
CHUNK_EDGES = 32


def edge_chunks(edges: np.ndarray, first_edge: np.ndarray, run: int = CHUNK_EDGES) -> tuple:
    """(first_chunk, chunk_first, chunk_bounds, chunk_box) for ``clearance_kernel``: each
    polygon's edges in runs of ``run``, each run's bounding circle (inflated for rounding:
    a lower bound on any of its edges' distance) and its least and greatest y and greatest x
    (widened: the inside count's crossing point may round past an edge's end)."""
    starts = [np.arange(first_edge[p], first_edge[p + 1], run) for p in range(len(first_edge) - 1)]
    first_chunk = np.concatenate([[0], np.cumsum([len(s) for s in starts])]).astype(np.int64)
    begin = np.concatenate(starts).astype(np.int64) if starts else np.zeros(0, dtype=np.int64)
    chunk_first = np.append(begin, first_edge[-1]).astype(np.int64)
    if not len(begin):
        return first_chunk, chunk_first, np.zeros((0, 3)), np.zeros((0, 3))
    x = np.concatenate([edges[:, 0], edges[:, 2]]).reshape(2, -1)
    y = np.concatenate([edges[:, 1], edges[:, 3]]).reshape(2, -1)
    low_x, high_x = np.minimum.reduceat(x.min(axis=0), begin), np.maximum.reduceat(x.max(axis=0), begin)
    low_y, high_y = np.minimum.reduceat(y.min(axis=0), begin), np.maximum.reduceat(y.max(axis=0), begin)
    centre_x, centre_y = 0.5 * (low_x + high_x), 0.5 * (low_y + high_y)
    run = np.repeat(np.arange(len(begin)), np.diff(chunk_first))
    reach = np.hypot(x - centre_x[run], y - centre_y[run]).max(axis=0)
    radius = np.maximum.reduceat(reach, begin) * (1 + 1e-12) + 1e-12
    chunk_bounds = np.ascontiguousarray(np.column_stack([centre_x, centre_y, radius]))
    chunk_box = np.ascontiguousarray(np.column_stack([low_y, high_y, high_x + 1e-12 * (1.0 + np.abs(high_x))]))
    return first_chunk, chunk_first, chunk_bounds, chunk_box


_prepared: Preparation | None = None
_prepare_lock = threading.Lock()


def is_prepared() -> bool:
    return _prepared is not None


def prepare() -> Preparation:
    """Load or compile the search's kernels now (once per process; later calls return at once).

    numba keeps compiled kernels in ``NUMBA_CACHE_DIR`` when that is set, else in
    ``__pycache__`` beside ``clearance_kernel.py`` when that is writable, else in the user's cache
    directory; with none writable they are compiled in each process. Its index holds a hash of
    the source file and numba's version, so an upgraded package never loads a stale kernel."""
    global _prepared
    with _prepare_lock:
        if _prepared is None:
            began = time.perf_counter()
            if clearance_kernel is None:
                # once per process (logging's last-resort handler prints it where none is set)
                logging.getLogger("fibration_ros").warning(
                    "numba is unavailable (%s): the search checks with the numpy reference checker "
                    "(the same answers, slower searches)", _UNAVAILABLE)
                _prepared = Preparation(False, 0.0, "none", None)
            else:
                clearance_kernel.warm_up()
                stats = clearance_kernel.arm_clearances.stats
                if stats.cache_misses:
                    cache = "compiled and cached" if stats.cache_path else "compiled, not cached"
                else:
                    cache = "loaded"
                _prepared = Preparation(True, time.perf_counter() - began, cache, stats.cache_path)
        return _prepared


def search_checker(scene: Scene, safety_margin: float = 0.0, exact_within: float = math.inf) -> ArmChecker:
    """The search's checker: compiled where numba is, else the reference checker (same bounds)."""
    prepare()
    if clearance_kernel is None:
        return ArmChecker(scene, safety_margin, exact_within)
    return SearchChecker(scene, safety_margin, exact_within)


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
        if geometry not in _CHUNKS:   # once per compiled obstacle set (verify._compiled shares it)
            _CHUNKS[geometry] = edge_chunks(np.ascontiguousarray(geometry.edges, dtype=float).reshape(-1, 4),
                                            self._first_edge)
        self._chunks = _CHUNKS[geometry]
        # the checker's geometry has no offset (verify._compiled), so these bound the polygons
        self._bounds = np.ascontiguousarray(np.column_stack([geometry.bound_centers, geometry.bound_radii])
                                            .reshape(polygons, 3), dtype=float)
        self._edges = np.ascontiguousarray(geometry.edges, dtype=float).reshape(-1, 4)
        self._circles = np.ascontiguousarray(np.column_stack([geometry.circle_centers, geometry.circle_radii])
                                             .reshape(-1, 3), dtype=float)
        self._reach = np.ascontiguousarray(chain_reach(self.lengths))
        # the kernel never sees inf: the far bound is finite, or larger than any clearance can be
        self._far = float(min(self.far_clearance, 1e300))
        self._tally = np.zeros(1, dtype=np.int64)   # the kernels' obstacle tests (obstacle_tests)

    def _obstacle_arrays(self) -> tuple:
        return (self.lengths, self._edges, self._first_edge, self._bounds, self._circles, self._far, self.radius,
                *self._chunks)

    def link_clearances(self, q: np.ndarray) -> np.ndarray:
        q = np.ascontiguousarray(q, dtype=float).reshape(-1, len(self.lengths))
        self.link_checks += q.size
        clearances = clearance_kernel.arm_clearances(q, *self._obstacle_arrays(), self._tally)
        self.obstacle_tests = int(self._tally[0])
        return clearances

    def certify_motions(self, qa: np.ndarray, qb: np.ndarray, clear_a: np.ndarray | None = None,
                        clear_b: np.ndarray | None = None) -> np.ndarray:
        qa = np.ascontiguousarray(qa, dtype=float).reshape(-1, len(self.lengths))
        qb = np.ascontiguousarray(qb, dtype=float).reshape(-1, len(self.lengths))
        clear_a = self.link_clearances(qa) if clear_a is None else np.ascontiguousarray(clear_a, dtype=float)
        clear_b = self.link_clearances(qb) if clear_b is None else np.ascontiguousarray(clear_b, dtype=float)
        ok, evaluated = clearance_kernel.certify_motions(
            qa, qb, clear_a.reshape(qa.shape), clear_b.reshape(qb.shape), self._reach, *self._obstacle_arrays(),
            MIN_INTERVAL, NEAR_END_SHARE, MIN_SWEEP, self._tally)
        self.link_checks += evaluated * len(self.lengths)
        self.obstacle_tests = int(self._tally[0])
        return ok
