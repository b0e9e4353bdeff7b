"""The search's clearances and motion checks, compiled (numba).

The bidirectional search certifies thousands of small batches (an extension, a bisection round,
a shortcut), and in numpy each costs more in per-call overhead than in arithmetic: on
ompl_constricted_10 the clearance calls were three quarters of the plan. Here one compiled loop
per configuration does the forward kinematics, skips every polygon whose bounding circle is
farther than the clearance found so far, and of the rest every run of edges whose own bounding
circle is (a 4,096-point outline beside a link: the runs near it, not all its edges); the motion check
bisects each motion depth first with the same rule as ``verify.ArmChecker.certify_motions``.

Only the search uses this, so its floating-point shortcuts cost time, never soundness: the
touch test's orientation signs and the even-odd inside count are plain floating point (within
~1e-12 m of an edge either may err), and every trajectory the planner returns is verified again
by the reference checker (exact orientation signs, shapely's inside test).

numba compiles these on the first call of a process and keeps the result in its cache (beside
this file when the install is writable, else in the user's cache directory), so later processes
load them in tens of milliseconds.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit



def _compiled(function):
    """numba's compiled function, cached on disk where numba finds a writable place (beside
    this file, else the user's cache directory); with none, compiled anew in each process."""
    try:
        return njit(cache=True)(function)
    except RuntimeError:   # numba: "cannot cache function ...: no locator available"
        return njit(function)


# depth-first bisection keeps at most this many pending intervals per motion; a motion that
# would need more counts as unverified (the search's safe side: it only loses that motion)
_STACK = 256


@_compiled
def _point_segment(px, py, ax, ay, bx, by):
    abx, aby = bx - ax, by - ay
    denom = abx * abx + aby * aby
    t = 0.0
    if denom > 0.0:
        t = min(max(((px - ax) * abx + (py - ay) * aby) / denom, 0.0), 1.0)
    dx, dy = px - ax - t * abx, py - ay - t * aby
    return math.sqrt(dx * dx + dy * dy)


@_compiled
def _turn(px, py, qx, qy, rx, ry):
    det = (px - rx) * (qy - ry) - (py - ry) * (qx - rx)
    return 1 if det > 0.0 else (-1 if det < 0.0 else 0)


@_compiled
def _within_box(px, py, qx, qy, rx, ry):
    return min(qx, rx) <= px <= max(qx, rx) and min(qy, ry) <= py <= max(qy, ry)


@_compiled
def _segment_distance(ax, ay, bx, by, cx, cy, dx, dy):
    """Distance between segments ab and cd, 0 when they meet (geometry.segment_segment_distance's
    rule with floating-point signs)."""
    if min(ax, bx) <= max(cx, dx) and min(cx, dx) <= max(ax, bx) \
            and min(ay, by) <= max(cy, dy) and min(cy, dy) <= max(ay, by):
        s1, s2 = _turn(cx, cy, dx, dy, ax, ay), _turn(cx, cy, dx, dy, bx, by)
        s3, s4 = _turn(ax, ay, bx, by, cx, cy), _turn(ax, ay, bx, by, dx, dy)
        if (s1 * s2 < 0 and s3 * s4 < 0) or (s1 == 0 and _within_box(ax, ay, cx, cy, dx, dy)) \
                or (s2 == 0 and _within_box(bx, by, cx, cy, dx, dy)) \
                or (s3 == 0 and _within_box(cx, cy, ax, ay, bx, by)) \
                or (s4 == 0 and _within_box(dx, dy, ax, ay, bx, by)):
            return 0.0
    return min(min(_point_segment(ax, ay, cx, cy, dx, dy), _point_segment(bx, by, cx, cy, dx, dy)),
               min(_point_segment(cx, cy, ax, ay, bx, by), _point_segment(dx, dy, ax, ay, bx, by)))


@_compiled
def _link_clearance(ax, ay, bx, by, edges, bounds, circles, far, chunks, tally):
    """Distance from link ab to the obstacles (no radius taken off), at most ``far``; adds the
    circles, bounding circles and edges it measured to ``tally[0]`` (the work clock's count).

    ``chunks`` = (first_chunk, chunk_first, chunk_bounds, chunk_box): polygon p's edges in runs
    (chunks first_chunk[p] .. first_chunk[p + 1] - 1, chunk c holding edges chunk_first[c] ..
    chunk_first[c + 1] - 1), each with its bounding circle and (least y, greatest y, greatest x
    widened for rounding). A chunk is measured only where its circle comes nearer than what was
    found, and counted for the inside test only where its box meets the ray from a to +x: an
    edge it skips can lower neither the distance nor flip the count, so the clearance is the
    one measuring every edge would give, bit for bit."""
    first_chunk, chunk_first, chunk_bounds, chunk_box = chunks
    best = far
    tally[0] += circles.shape[0]
    for c in range(circles.shape[0]):
        best = min(best, _point_segment(circles[c, 0], circles[c, 1], ax, ay, bx, by) - circles[c, 2])
    for p in range(bounds.shape[0]):
        if best <= 0.0:
            break   # the link meets an obstacle: its clearance is 0 whatever the rest holds
        tally[0] += 1
        if _point_segment(bounds[p, 0], bounds[p, 1], ax, ay, bx, by) - bounds[p, 2] >= best:
            continue   # its bounding circle is farther than what was found: so is the polygon
        nearest, inside = math.inf, False
        for k in range(first_chunk[p], first_chunk[p + 1]):
            tally[0] += 1
            near = _point_segment(chunk_bounds[k, 0], chunk_bounds[k, 1], ax, ay, bx, by) - chunk_bounds[k, 2] \
                < min(best, nearest)
            # an edge counts when it crosses y = ay to the right of a: only in a box that does
            counted = chunk_box[k, 0] <= ay < chunk_box[k, 1] and ax < chunk_box[k, 2]
            if not (near or counted):
                continue
            tally[0] += chunk_first[k + 1] - chunk_first[k]
            for e in range(chunk_first[k], chunk_first[k + 1]):
                x1, y1, x2, y2 = edges[e, 0], edges[e, 1], edges[e, 2], edges[e, 3]
                if near:
                    nearest = min(nearest, _segment_distance(ax, ay, bx, by, x1, y1, x2, y2))
                # even-odd count of a ray from a to +x: inside the polygon (its holes included)
                if counted and (y1 > ay) != (y2 > ay) and ax < x1 + (ay - y1) * (x2 - x1) / (y2 - y1):
                    inside = not inside
        best = min(best, 0.0 if inside else nearest)
    return max(best, 0.0)


@_compiled
def _configuration(q, lengths, edges, bounds, circles, far, radius, chunks, out, tally):
    x = y = phi = 0.0
    for k in range(lengths.shape[0]):
        phi += q[k]
        nx, ny = x + lengths[k] * math.cos(phi), y + lengths[k] * math.sin(phi)
        out[k] = _link_clearance(x, y, nx, ny, edges, bounds, circles, far, chunks, tally) - radius
        x, y = nx, ny


@_compiled
def arm_clearances(q, lengths, edges, first_edge, bounds, circles, far, radius, first_chunk, chunk_first,
                   chunk_bounds, chunk_box, tally):
    """(M, n) clearance of each link of each configuration q[m] (the link radius taken off);
    the obstacle tests it made are added to ``tally[0]``. ``first_edge``: polygon p's edges are
    first_edge[p] .. first_edge[p + 1] - 1 (its chunks, ``_link_clearance``, say the same)."""
    out = np.empty(q.shape)
    chunks = (first_chunk, chunk_first, chunk_bounds, chunk_box)
    for m in range(q.shape[0]):
        _configuration(q[m], lengths, edges, bounds, circles, far, radius, chunks, out[m], tally)
    return out


@_compiled
def certify_motions(qa, qb, clear_a, clear_b, reach, lengths, edges, first_edge, bounds, circles, far, radius,
                    first_chunk, chunk_first, chunk_bounds, chunk_box, min_interval, near_end_share, min_sweep, tally):
    """(M,) bool: qa[m] -> qb[m] certified by ``verify.ArmChecker.certify_motions``' rule (an
    interval [t0, t1] holds when c_k(t0) + c_k(t1) > D_k (t1 - t0) for every link, else it is
    halved; too short an interval fails the motion), and how many configurations it evaluated;
    the obstacle tests it made are added to ``tally[0]``."""
    count, n = qa.shape
    chunks = (first_chunk, chunk_first, chunk_bounds, chunk_box)
    ok = np.zeros(count, dtype=np.bool_)
    starts, ends = np.empty(_STACK), np.empty(_STACK)
    lower, upper = np.empty((_STACK, n)), np.empty((_STACK, n))
    bound, mid_q, mid_c = np.empty(n), np.empty(n), np.empty(n)
    evaluated = 0
    for m in range(count):
        if (clear_a[m] <= 0.0).any() or (clear_b[m] <= 0.0).any():
            continue
        for k in range(n):
            bound[k] = 0.0
            for i in range(k + 1):
                bound[k] += abs(qb[m, i] - qa[m, i]) * reach[i, k]
        starts[0], ends[0], lower[0], upper[0] = 0.0, 1.0, clear_a[m], clear_b[m]
        pending, holds = 1, True
        while pending and holds:
            pending -= 1
            t0, t1 = starts[pending], ends[pending]
            covered = True
            for k in range(n):
                if lower[pending, k] + upper[pending, k] <= bound[k] * (t1 - t0):
                    covered = False
                    break
            if covered:
                continue
            sweep = bound.max() * (t1 - t0)
            if t1 - t0 < min(min_interval, near_end_share * min(t0, 1.0 - t1)) or sweep < min_sweep \
                    or pending + 2 > _STACK:
                holds = False
                break
            mid = 0.5 * (t0 + t1)
            for k in range(n):
                mid_q[k] = qa[m, k] + mid * (qb[m, k] - qa[m, k])
            _configuration(mid_q, lengths, edges, bounds, circles, far, radius, chunks, mid_c, tally)
            evaluated += 1
            if (mid_c <= 0.0).any():
                holds = False
                break
            # the right half waits below the left one
            starts[pending + 1], ends[pending + 1] = mid, t1
            lower[pending + 1], upper[pending + 1] = mid_c, upper[pending]
            starts[pending], ends[pending] = t0, mid
            upper[pending] = mid_c
            pending += 2
        ok[m] = holds
    return ok, evaluated


def warm_up() -> None:
    """Load (or compile) every kernel now, on an empty scene: the first search then pays
    nothing for it (numba resolves the functions per argument types, not per values)."""
    q, lengths, reach = np.zeros((1, 2)), np.ones(2), np.ones((2, 2))
    empty = (np.zeros((0, 4)), np.zeros(1, dtype=np.int64), np.zeros((0, 3)), np.zeros((0, 3)), 1.0, 0.0,
             np.zeros(1, dtype=np.int64), np.zeros(1, dtype=np.int64), np.zeros((0, 3)), np.zeros((0, 3)))
    tally = np.zeros(1, dtype=np.int64)
    clear = arm_clearances(q, lengths, *empty, tally)
    certify_motions(q, q + 0.1, clear, clear, reach, lengths, *empty, 1.0 / 4096, 0.125, 1e-12, tally)
