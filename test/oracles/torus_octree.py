"""The whole-box oracle, adaptive: an octree (2^n-tree) over the configuration box, for arms up to
5R and with joint limits. It shares no code with the planner (its own forward kinematics, its own
segment-obstacle distances, its own labelling and connectivity); with ``torus_oracle`` it shares
only that module's compiled distance functions, which the planner never sees.

The box. A continuous joint's axis is the circle [-pi, pi) (it wraps); a limited joint's axis is
its interval [lower, upper] exactly, never wrapped, however wide (a joint limited to [-3.5, 3.5]
is an interval 7 rad long: q and q + 2 pi are two states of that joint). Each axis is tiled by
``root`` cells; a cell of depth d is one of the 2^n children of a cell of depth d - 1, so the
leaves of the tree always partition the box into closed dyadic boxes.

A cell (centre q, half-width h_i on axis i) is
- certainly blocked when some point of some link k lies deeper in an obstacle (grown by the link
  radius) than b_k = sum_{i<=k} h_i (l_i + .. + l_k), the most any point of link k moves inside the
  cell (turning joint i by at most h_i moves a point by at most h_i times its distance to joint i,
  at most l_i + .. + l_k): every configuration of the closed cell collides;
- certainly free when every link's clearance exceeds its b_k: every configuration is free;
- mixed otherwise. Only mixed cells are split, and only those a flood from the start reaches.

Connectivity: two leaves are neighbours when they share a piece of an (n-1)-dimensional face
(across a seam on a continuous axis too). The leaves around any point of the box are connected
through such faces (near the point each leaf covers a block of the 2^n orthants around it, and
orthants differing in one sign are covered by one leaf or by two sharing a face there), so a
continuous motion, which can only pass from a leaf to another through a point both hold, never
leaves the face-connected component of not-blocked leaves it starts in (every closed leaf around
a point of a free motion holds that free point and so is not certainly blocked).

The answers, at a depth D (mixed leaves are split down to depth D where the flood meets them):
- "infeasible": the start's component of not-blocked leaves holds no leaf that may meet the goal
  (point goal: the centre's tip within tolerance + b_n; pose goal: and the last link's angle
  within its tolerance + sum h_i; joint goal: the leaf's box meets the goal's tolerance box);
- "feasible": a chain of face-neighbouring certainly free leaves joins the start's leaf to a leaf
  that reaches the goal (its centre satisfies a point or pose goal with a margin; for a joint goal
  the leaf holds ``joint_goal_point``). The witness is start -> centre -> centre ... -> end: two
  face-neighbouring dyadic boxes A, B (B no larger) have B's other coordinates inside A's, so the
  segment between their centres stays in A then B (it leaves A where it crosses their common face,
  and from there deviates from B's centre by at most h_B (h_A - h_B) / (h_A + h_B) < h_B); both are
  certainly free, so the motion is. ``Verdict.path`` holds it, unwrapped on continuous joints.
- None when neither holds at the deepest depth that fits in ``max_nodes``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from oracles.torus_oracle import (BLOCKED, DEPTH_SAMPLES, FREE, MARGIN, MAY_REACH, REACHING, _compiled_obstacles,
                                  _nb_inside, _nb_polygon_depth,
                                  _nb_segment_segment_distance)

UNSET = 128          # a root cell not classified yet
SEEN = 1
OPEN_MODE, FREE_MODE = 0, 1
FOUND, EXHAUSTED, START_EXCLUDED, CLOSED = 1, 2, 3, 0
POINT_GOAL, JOINT_GOAL, POSE_GOAL = 0, 1, 2


# ---- one cell ------------------------------------------------------------------------------

@numba.njit(cache=True, inline="always")
def _point_bound(px, py, xs, ys, levers, k, h):
    """The most the point P of link k can move inside the cell: sum_{i<=k} h_i D_i with
    D_i = |P - J_i| + levers[i], its distance to joint i at the centre plus the most that
    distance changes inside the cell (``_levers``)."""
    bound = MARGIN
    for i in range(k + 1):
        bound += h[i] * (math.hypot(px - xs[i], py - ys[i]) + levers[i])
    return bound


@numba.njit(cache=True)
def _levers(h, reach, k, levers):
    """levers[i] = sum_{i<j<=k} h_j (l_j + .. + l_k): |P - J_i| depends on joints i+1..k only, and
    turning joint j by at most h_j changes it by at most h_j |P - J_j| <= h_j (l_j + .. + l_k)."""
    for i in range(k + 1):
        levers[i] = 0.0
        for j in range(i + 1, k + 1):
            levers[i] += h[j] * reach[j, k]


@numba.njit(cache=True)
def _circle_status(xs, ys, levers, k, h, bound, circles, free):
    """(BLOCKED, or the free flag so far) of link k (J_k -> J_k+1) against the grown circles:
    blocked when its point nearest a centre (the deepest) lies deeper than that point moves;
    not free when the link comes within ``bound`` (its farthest-moving point's) of one."""
    ax, ay, bx, by = xs[k], ys[k], xs[k + 1], ys[k + 1]
    abx, aby = bx - ax, by - ay
    length2 = abx * abx + aby * aby
    for c in range(circles.shape[0]):
        cx, cy, r = circles[c, 0], circles[c, 1], circles[c, 2]
        t = ((cx - ax) * abx + (cy - ay) * aby) / length2 if length2 > 0.0 else 0.0
        t = min(1.0, max(0.0, t))
        px, py = ax + t * abx, ay + t * aby
        signed = math.hypot(cx - px, cy - py) - r
        if signed > bound:
            continue
        free = False
        if -signed > _point_bound(px, py, xs, ys, levers, k, h):
            return BLOCKED, free
    return 0, free


@numba.njit(cache=True)
def _polygon_status(xs, ys, levers, k, h, bound, length, edges, first, last, disc, radius, samples, free):
    """(BLOCKED, or the free flag so far) of link k against one polygon grown by ``radius``:
    blocked when a sampled point lies deeper than it moves (the depth at a sample is a lower
    bound on the link's deepest)."""
    ax, ay, bx, by = xs[k], ys[k], xs[k + 1], ys[k + 1]
    if math.hypot(disc[0] - ax, disc[1] - ay) - disc[2] - radius > length + bound:
        return 0, free   # no point of the link comes within ``bound`` of the grown polygon
    for s in samples:
        px, py = ax + s * (bx - ax), ay + s * (by - ay)
        if _nb_polygon_depth(px, py, edges, first, last, radius) > _point_bound(px, py, xs, ys, levers, k, h):
            return BLOCKED, False
    if free:
        to_edges = np.inf
        for e in range(first, last):
            to_edges = min(to_edges, _nb_segment_segment_distance(ax, ay, bx, by, edges[e, 0], edges[e, 1],
                                                                  edges[e, 2], edges[e, 3]))
        # no boundary crossing: the segment is inside iff an endpoint is
        if to_edges == 0.0 or _nb_inside(ax, ay, edges, first, last) or to_edges - radius <= bound:
            free = False
    return 0, free


@numba.njit(cache=True)
def _arm_status(q, h, geometry):
    """BLOCKED, FREE or 0 for the closed cell of centre q and half-widths h; also returns the
    centre's tip, its last link's absolute angle and the most the tip moves in the cell."""
    lengths, reach, circles, edges, polygon_edges, discs, radius, samples = geometry
    n = lengths.size
    xs, ys, levers = np.zeros(n + 1), np.zeros(n + 1), np.empty(n)
    phi, free = 0.0, True
    for k in range(n):
        phi += q[k]
        xs[k + 1], ys[k + 1] = xs[k] + lengths[k] * math.cos(phi), ys[k] + lengths[k] * math.sin(phi)
        _levers(h, reach, k, levers)
        # the link's farthest-moving point is an end: |P - J_i| is largest at one
        bound = max(_point_bound(xs[k], ys[k], xs, ys, levers, k, h),
                    _point_bound(xs[k + 1], ys[k + 1], xs, ys, levers, k, h))
        blocked, free = _circle_status(xs, ys, levers, k, h, bound, circles, free)
        for p in range(discs.shape[0]):
            if blocked:
                break
            blocked, free = _polygon_status(xs, ys, levers, k, h, bound, lengths[k], edges, polygon_edges[p],
                                            polygon_edges[p + 1], discs[p], radius, samples, free)
        if blocked:
            return BLOCKED, 0.0, 0.0, phi, bound
    return (FREE if free else 0), xs[n], ys[n], phi, bound


@numba.njit(cache=True, inline="always")
def _wrapped(value):
    return (value + math.pi) % (2 * math.pi) - math.pi


@numba.njit(cache=True)
def _goal_bits(state, q, h, tip_x, tip_y, phi, tip_bound, goal, wraps):
    """REACHING / MAY_REACH of a classified cell (see the module docstring)."""
    kind, values, target, end = goal
    gx, gy, tolerance, theta, angle_tolerance, joint_tolerance = values
    bits = 0
    if kind == JOINT_GOAL:
        may, holds_end = True, True
        for i in range(q.size):
            offset = q[i] - target[i]
            to_end = q[i] - end[i]
            if wraps[i]:
                offset, to_end = _wrapped(offset), _wrapped(to_end)
            may = may and abs(offset) <= h[i] + joint_tolerance + MARGIN
            holds_end = holds_end and abs(to_end) <= h[i]
        if may:
            bits |= MAY_REACH
        if holds_end and state == FREE:
            bits |= REACHING
        return bits
    miss = math.hypot(tip_x - gx, tip_y - gy)
    turn = abs(_wrapped(phi - theta)) if kind == POSE_GOAL else 0.0
    spread = 0.0
    for i in range(q.size):
        spread += h[i]
    if miss <= tolerance + tip_bound + MARGIN and (kind != POSE_GOAL or turn <= angle_tolerance + spread + MARGIN):
        bits |= MAY_REACH
    if state == FREE and miss < tolerance - MARGIN and (kind != POSE_GOAL or turn < angle_tolerance - MARGIN):
        bits |= REACHING
    return bits


@numba.njit(cache=True)
def _classify(q, h, geometry, goal, wraps):
    state, tip_x, tip_y, phi, bound = _arm_status(q, h, geometry)
    if state == BLOCKED:
        return np.uint8(BLOCKED)
    return np.uint8(state | _goal_bits(state, q, h, tip_x, tip_y, phi, bound, goal, wraps))


# ---- the tree -------------------------------------------------------------------------------

@numba.njit(cache=True)
def _cell(index, depth, axes):
    """Centre and half-widths of the cell of ``index`` (per axis) at ``depth``."""
    low, width, wraps, roots = axes
    scale = 1.0 / (1 << depth)
    q = np.empty(index.size)
    h = np.empty(index.size)
    for i in range(index.size):
        q[i] = low[i] + (index[i] + 0.5) * width[i] * scale
        h[i] = 0.5 * width[i] * scale
    return q, h


@numba.njit(cache=True, inline="always")
def _root_node(index, depth, roots):
    """The root cell holding the cell of ``index`` at ``depth``."""
    node = 0
    for i in range(index.size):
        node = node * roots[i] + (index[i] >> depth)
    return node


@numba.njit(cache=True)
def _classify_root(status, node, index, depth, axes, geometry, goal):
    """Classify a root cell on first use (only roots are left UNSET)."""
    q, h = _cell(index, depth, axes)
    status[node] = _classify(q, h, geometry, goal, axes[2])


@numba.njit(cache=True)
def _split(tree, count, node, index, depth, axes, geometry, goal):
    """Give a mixed leaf its 2^n classified children; the new node count, or -1 when full."""
    status, child = tree[0], tree[1]
    n = index.size
    if count + (1 << n) > status.size:
        return -1
    child[node] = count
    sub = np.empty(n, dtype=np.int64)
    for c in range(1 << n):
        for i in range(n):
            sub[i] = 2 * index[i] + ((c >> i) & 1)
        q, h = _cell(sub, depth + 1, axes)
        status[count + c] = _classify(q, h, geometry, goal, axes[2])
        child[count + c] = -1
    return count + (1 << n)


@numba.njit(cache=True, inline="always")
def _child_towards(child, node, target, target_depth, depth):
    """The child of ``node`` (at ``depth``) on the way to the cell ``target`` at ``target_depth``."""
    offset = 0
    shift = target_depth - depth - 1
    for i in range(target.size):
        offset |= ((target[i] >> shift) & 1) << i
    return child[node] + offset


# ---- the flood ------------------------------------------------------------------------------
# ``state`` holds the node count, the record count and the found record; records are the flood's
# members in the order met (node, depth, index at that depth, the record it was met from).

RECORDS_FULL = 4


@numba.njit(cache=True, inline="always")
def _member(state, mode):
    if mode == FREE_MODE:
        return (state & FREE) != 0
    return (state & BLOCKED) == 0


@numba.njit(cache=True, inline="always")
def _splittable(state):
    """A leaf worth splitting: mixed, or one that may meet the goal without reaching it (its
    children's goal bits are sharper)."""
    if state & BLOCKED:
        return False
    return (state & FREE) == 0 or (state & (MAY_REACH | REACHING)) == MAY_REACH


@numba.njit(cache=True)
def _start_leaf(tree, state, axes, geometry, goal, start, max_depth, index):
    """(node, depth) of the leaf holding ``start`` (the cell index at ``max_depth``), splitting
    splittable leaves on the way (``index`` gets the leaf's index); node -1 when the tree is full."""
    status, child = tree[0], tree[1]
    node = _root_node(start, max_depth, axes[3])
    depth = 0
    while True:
        for i in range(start.size):
            index[i] = start[i] >> (max_depth - depth)
        if status[node] == UNSET:
            _classify_root(status, node, index, depth, axes, geometry, goal)
        if child[node] < 0:
            if not (_splittable(status[node]) and depth < max_depth):
                return node, depth
            grown = _split(tree, state[0], node, index, depth, axes, geometry, goal)
            if grown < 0:
                return -1, depth
            state[0] = grown
        node = _child_towards(child, node, start, max_depth, depth)
        depth += 1


@numba.njit(cache=True, inline="always")
def _visit(status, seen, state, nodes, depths, indices, parents, node, depth, index, parent, mode):
    """Meet a leaf: record it when it is a member not met before; FOUND when it has the target
    bit (MAY_REACH in OPEN_MODE, REACHING in FREE_MODE)."""
    if seen[node]:
        return 0
    seen[node] = SEEN
    if not _member(status[node], mode):
        return 0
    r = state[1]
    if r == nodes.size:
        return RECORDS_FULL
    nodes[r], depths[r], parents[r] = node, depth, parent
    for i in range(index.size):
        indices[r, i] = index[i]
    state[1] = r + 1
    if status[node] & (REACHING if mode == FREE_MODE else MAY_REACH):
        state[2] = r
        return FOUND
    return 0


@numba.njit(cache=True)
def _expand(tree, state, axes, geometry, goal, records, stack, neighbour, head, max_depth, mode):
    """Meet the leaves across every face of record ``head`` (wrapping on continuous axes): for
    each face, the leaf holding the same-size neighbour cell when it is no smaller, else the
    leaves inside that cell on the face's side, splitting splittable leaves down to
    ``max_depth``."""
    status, child, seen = tree
    nodes, depths, indices, parents = records
    stack_nodes, stack_depths, stack_indices, index = stack
    roots, wraps = axes[3], axes[2]
    depth, n = depths[head], neighbour.size
    for axis in range(n):
        for step in (-1, 1):
            for i in range(n):
                neighbour[i] = indices[head, i]
            neighbour[axis] += step
            span = roots[axis] << depth
            if neighbour[axis] < 0 or neighbour[axis] >= span:
                if not wraps[axis]:
                    continue
                neighbour[axis] %= span
            side = 0 if step > 0 else 1   # the neighbour's children facing this leaf
            stack_nodes[0], stack_depths[0] = _root_node(neighbour, depth, roots), 0
            for i in range(n):
                stack_indices[0, i] = neighbour[i] >> depth
            top = 1
            while top:
                top -= 1
                x, e = stack_nodes[top], stack_depths[top]
                for i in range(n):
                    index[i] = stack_indices[top, i]
                if status[x] == UNSET:
                    _classify_root(status, x, index, e, axes, geometry, goal)
                if child[x] < 0:
                    if not (_splittable(status[x]) and e < max_depth):
                        code = _visit(status, seen, state, nodes, depths, indices, parents, x, e, index, head, mode)
                        if code:
                            return code
                        continue
                    grown = _split(tree, state[0], x, index, e, axes, geometry, goal)
                    if grown < 0:
                        return EXHAUSTED
                    state[0] = grown
                if e < depth:   # the child on the way to the neighbour cell
                    stack_nodes[top], stack_depths[top] = _child_towards(child, x, neighbour, depth, e), e + 1
                    for i in range(n):
                        stack_indices[top, i] = neighbour[i] >> (depth - e - 1)
                    top += 1
                    continue
                for c in range(1 << n):   # below it, the children on the face's side
                    if ((c >> axis) & 1) == side:
                        stack_nodes[top], stack_depths[top] = child[x] + c, e + 1
                        for i in range(n):
                            stack_indices[top, i] = 2 * index[i] + ((c >> i) & 1)
                        top += 1
    return 0


@numba.njit(cache=True)
def _flood(tree, state, axes, geometry, goal, records, start, max_depth, mode):
    """Breadth-first flood from the start's leaf over member leaves (OPEN_MODE: not certainly
    blocked; FREE_MODE: certainly free), splitting the leaves it meets (``_splittable``) down to
    ``max_depth``; stops at the first member with the target bit (FOUND). CLOSED when the
    component holds none; EXHAUSTED / RECORDS_FULL when the tree / the records ran out of room."""
    seen, n = tree[2], start.size
    seen[:] = 0
    state[1], state[2] = 0, -1
    stack = (np.empty((max_depth + 2) << n, dtype=np.int64), np.empty((max_depth + 2) << n, dtype=np.int64),
             np.empty(((max_depth + 2) << n, n), dtype=np.int64), np.empty(n, dtype=np.int64))
    neighbour = np.empty(n, dtype=np.int64)
    node, depth = _start_leaf(tree, state, axes, geometry, goal, start, max_depth, neighbour)
    if node < 0:
        return EXHAUSTED
    if not _member(tree[0][node], mode):
        return START_EXCLUDED
    code = _visit(tree[0], seen, state, records[0], records[1], records[2], records[3], node, depth, neighbour, -1,
                  mode)
    head = 0
    while code == 0 and head < state[1]:
        code = _expand(tree, state, axes, geometry, goal, records, stack, neighbour, head, max_depth, mode)
        head += 1
    return code


# ---- the scene, the goal and the answer -----------------------------------------------------

@dataclass
class Verdict:
    """The oracle's answer: "feasible", "infeasible" or None; the depth it was decided at (the
    deepest tried when undecided), the tree's node count, and a feasible answer's witness path."""

    answer: str | None
    depth: int
    nodes: int
    path: np.ndarray | None = None

    def __str__(self) -> str:
        return str(self.answer)


def _axes(arm, root: int):
    """(low, root cell width, wraps, root cells) per joint: a continuous joint's circle in ``root``
    cells, a limited joint's interval in as many cells of about the same width (at least one)."""
    low, width, wraps, roots = [], [], [], []
    for limit in arm.joint_limits:
        if limit is None:
            low.append(-math.pi), width.append(2 * math.pi / root), wraps.append(True), roots.append(root)
            continue
        span = float(limit[1]) - float(limit[0])
        cells = max(1, math.ceil(span / (2 * math.pi / root) - 1e-9))
        low.append(float(limit[0])), width.append(span / cells), wraps.append(False), roots.append(cells)
    return (np.array(low), np.array(width), np.array(wraps), np.array(roots, dtype=np.int64))


def _geometry(scene):
    arm = scene.arm
    lengths = np.asarray(arm.link_lengths, dtype=float)
    n = len(lengths)
    # reach[i, k] = l_i + .. + l_k: the farthest a point of link k lies from joint i
    reach = np.array([[lengths[i:k + 1].sum() if i <= k else 0.0 for k in range(n)] for i in range(n)])
    circles, edges, polygon_edges, discs = _compiled_obstacles(scene.obstacles, arm.link_radius)
    return (lengths, reach, circles, edges, polygon_edges, discs, float(arm.link_radius), DEPTH_SAMPLES)


def joint_goal_point(arm, query) -> np.ndarray | None:
    """A configuration inside a joint goal's tolerance box and the limits, with a margin: the
    target with each limited joint moved into its limits (None when that leaves the box)."""
    target = np.asarray(query.goal_joints, dtype=float)
    tolerance = query.goal_joint_tolerance
    point = target.copy()
    for i, limit in enumerate(arm.joint_limits):
        if limit is not None:
            point[i] = min(max(point[i], limit[0]), limit[1])
    margin = 1e-9 * (1 + np.abs(target))
    return point if (np.abs(point - target) <= tolerance - margin).all() else None


def _goal(scenario):
    arm, query = scenario.scene.arm, scenario.query
    n = arm.n
    values = np.zeros(6)
    target, end = np.zeros(n), np.full(n, np.nan)
    if query.kind == "joints":
        kind = JOINT_GOAL
        values[5] = query.goal_joint_tolerance
        target = np.asarray(query.goal_joints, dtype=float)
        point = joint_goal_point(arm, query)
        if point is not None:
            end = point
    else:
        kind = POSE_GOAL if query.kind == "pose" else POINT_GOAL
        values[:3] = (*query.goal, query.goal_tolerance)
        if query.kind == "pose":
            values[3:5] = (query.goal_theta, query.goal_orientation_tolerance)
    return (np.int64(kind), values, target, end)


def _start_index(arm, query, axes, depth: int) -> np.ndarray | None:
    low, width, wraps, roots = axes
    q = np.asarray(query.start, dtype=float)
    q = np.where(wraps, (q + math.pi) % (2 * math.pi) - math.pi, q)
    cells = roots << depth
    index = np.floor((q - low) / (width / (1 << depth))).astype(np.int64)
    if ((~wraps) & ((index < -1) | (index > cells))).any():
        return None   # the start outside its limits: this oracle says nothing
    return np.clip(index, 0, cells - 1)


def _path(scenario, axes, depths, indices, parents, found: int) -> np.ndarray:
    """start -> the centres of the leaves from the start's to the found one (-> the joint goal's
    point), unwrapped on continuous joints."""
    chain = []
    while found >= 0:
        chain.append(found)
        found = parents[found]
    low, width, wraps, _ = axes
    centres = [low + (indices[r] + 0.5) * width / (1 << int(depths[r])) for r in chain[::-1]]
    query = scenario.query
    points = [np.asarray(query.start, dtype=float)] + centres
    if query.kind == "joints":
        points.append(joint_goal_point(scenario.scene.arm, query))
    path = [points[0]]
    for point in points[1:]:
        step = point - path[-1]
        path.append(path[-1] + np.where(wraps, (step + math.pi) % (2 * math.pi) - math.pi, step))
    return np.array(path)


def _empty_tree(size: int):
    return (np.full(size, UNSET, dtype=np.uint8), np.full(size, -1, dtype=np.int32), np.zeros(size, dtype=np.uint8))


def _empty_records(size: int, n: int):
    # compact: a 5R flood can hold millions of records
    return (np.empty(size, dtype=np.int32), np.empty(size, dtype=np.int16), np.empty((size, n), dtype=np.int32),
            np.empty(size, dtype=np.int32))


class _Tree:
    """The tree and the flood's records, grown (doubled) when a flood runs out of room."""

    def __init__(self, scenario, root: int, max_nodes: int):
        arm = scenario.scene.arm
        self.scenario, self.max_nodes = scenario, max_nodes
        self.axes = _axes(arm, root)
        self.geometry, self.goal = _geometry(scenario.scene), _goal(scenario)
        first = int(np.prod(self.axes[3]))
        self.tree = _empty_tree(min(max_nodes, max(4 * first, 1 << 16)))
        self.records = _empty_records(1 << 14, arm.n)
        self.state = np.array([first, 0, -1], dtype=np.int64)

    @property
    def nodes(self) -> int:
        return int(self.state[0])

    def flood(self, start: np.ndarray, depth: int, mode: int) -> int | None:
        """The flood's code; None when the tree would exceed ``max_nodes``."""
        while True:
            code = _flood(self.tree, self.state, self.axes, self.geometry, self.goal, self.records, start,
                          depth, mode)
            if code == RECORDS_FULL:
                size = 2 * self.records[0].size
                self.records = tuple(np.concatenate([a, np.empty((size - len(a),) + a.shape[1:], a.dtype)])
                                     for a in self.records)
            elif code == EXHAUSTED:
                if self.tree[0].size >= self.max_nodes:
                    return None
                size = min(self.max_nodes, 2 * self.tree[0].size)
                self.tree = tuple(np.concatenate([a, np.full(size - a.size, fill, dtype=a.dtype)])
                                  for a, fill in zip(self.tree, (UNSET, -1, 0)))
            else:
                return code

    def path(self) -> np.ndarray:
        _, depths, indices, parents = self.records
        return _path(self.scenario, self.axes, depths, indices, parents, int(self.state[2]))


def decide(scenario, max_depth: int = 7, root: int = 8, max_nodes: int = 20_000_000,
           min_depth: int = 1) -> Verdict:
    """Decide the scenario (any goal kind, joint limits modelled) at depths min_depth ..
    max_depth in turn, stopping at the first that decides or when the tree would exceed
    ``max_nodes`` nodes: at each depth a flood of the certainly free leaves looks for a witness,
    then a flood of the not-blocked ones for a closed component."""
    arm, query = scenario.scene.arm, scenario.query
    tree = _Tree(scenario, root, max_nodes)
    for depth in range(min_depth, max_depth + 1):
        start = _start_index(arm, query, tree.axes, depth)
        if start is None:
            return Verdict(None, depth, tree.nodes)
        code = tree.flood(start, depth, FREE_MODE)
        if code == FOUND:
            return Verdict("feasible", depth, tree.nodes, tree.path())
        code = None if code is None else tree.flood(start, depth, OPEN_MODE)
        if code == CLOSED:
            return Verdict("infeasible", depth, tree.nodes)
        if code is None or code == START_EXCLUDED:
            return Verdict(None, depth, tree.nodes)   # out of room, or the start's leaf blocked (rounding)
    return Verdict(None, max_depth, tree.nodes)
