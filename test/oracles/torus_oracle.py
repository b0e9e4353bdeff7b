"""An independent oracle for small n: a conservative grid over the whole torus T^n.

It shares no code with the planner's geometry or stages (its own forward kinematics, its own
exact segment-obstacle distances), so the tests can hold the planner's answers against it.

A cell (centre q, half-width h per joint) is
- certainly blocked when some point of some link k lies deeper in an obstacle (grown by the link
  radius) than b_k = h * sum_{i<=k} (l_i + .. + l_k), the most any point of link k moves inside the
  cell (joint i moves a point by at most h times its distance to joint i, which is at most
  l_i + .. + l_k): then every configuration of the closed cell collides;
- certainly free when every link's clearance exceeds its b_k: then every configuration is free.

Answers:
- "infeasible" when the start's face-connected component (wrap-around on every joint) of cells
  not certainly blocked holds no cell whose tip can come within the tolerance of the goal (tip of
  the centre within tolerance + b_n). A continuous collision-free motion passes only through
  closed cells holding a free configuration, none certainly blocked, and where it crosses from a
  cell to another all the closed cells around the crossing point are such cells, face-connected
  among themselves; so it never leaves that component, and its end would be such a cell.
- "feasible" when a face-connected path of certainly free cells joins the start's cell to a cell
  whose centre's tip is within the tolerance (with a margin): the straight motions start -> centre
  and centre -> neighbouring centre stay inside the union of the two closed free cells.
- None otherwise, and for arms with joint limits (not modelled here).
"""
from __future__ import annotations

import math

import numba
import numpy as np
import shapely
from scipy import ndimage
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

# samples along a link where the depth inside a polygon is measured (a lower bound on the deepest)
DEPTH_SAMPLES = np.linspace(0.0, 1.0, 9)
MARGIN = 1e-9


def _point_segment_distance(px, py, ax, ay, bx, by):
    abx, aby = bx - ax, by - ay
    length2 = abx * abx + aby * aby
    t = np.clip(((px - ax) * abx + (py - ay) * aby) / np.where(length2 > 0, length2, 1.0), 0.0, 1.0)
    return np.hypot(px - ax - t * abx, py - ay - t * aby)


def _orientation(ax, ay, bx, by, cx, cy):
    return (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)


def _segment_segment_distance(ax, ay, bx, by, cx, cy, dx, dy):
    """0 when the segments meet (touching counts), else the distance between them."""
    o1, o2 = _orientation(ax, ay, bx, by, cx, cy), _orientation(ax, ay, bx, by, dx, dy)
    o3, o4 = _orientation(cx, cy, dx, dy, ax, ay), _orientation(cx, cy, dx, dy, bx, by)
    crossing = (o1 * o2 < 0) & (o3 * o4 < 0)
    nearest = np.minimum(np.minimum(_point_segment_distance(ax, ay, cx, cy, dx, dy),
                                    _point_segment_distance(bx, by, cx, cy, dx, dy)),
                         np.minimum(_point_segment_distance(cx, cy, ax, ay, bx, by),
                                    _point_segment_distance(dx, dy, ax, ay, bx, by)))
    return np.where(crossing, 0.0, nearest)


class _Obstacles:
    """Circles as (centre, radius); polygons as shapely shapes plus their boundary edges."""

    def __init__(self, obstacles, link_radius: float):
        self.link_radius = link_radius
        self.circles = [(np.asarray(o.center, dtype=float), float(o.radius)) for o in obstacles
                        if hasattr(o, "radius")]
        self.polygons = []
        for o in obstacles:
            if hasattr(o, "shell"):
                shape = shapely.Polygon(o.shell, o.holes)
                rings = [np.asarray(shape.exterior.coords)] + [np.asarray(r.coords) for r in shape.interiors]
                edges = np.vstack([np.hstack([ring[:-1], ring[1:]]) for ring in rings])
                self.polygons.append((shape, edges))

    def clearance_and_depth(self, ax, ay, bx, by):
        """Per segment: its distance to the grown obstacles (0 when it meets one) and a lower bound
        on how deep its deepest point lies inside one (<= 0 when it lies in none)."""
        r = self.link_radius
        clearance = np.full(ax.shape, np.inf)
        depth = np.full(ax.shape, -np.inf)
        for centre, radius in self.circles:
            signed = _point_segment_distance(centre[0], centre[1], ax, ay, bx, by) - (radius + r)
            clearance = np.minimum(clearance, np.maximum(signed, 0.0))
            depth = np.maximum(depth, -signed)   # exact: the point nearest the centre is deepest
        for shape, edges in self.polygons:
            to_edges = np.full(ax.shape, np.inf)
            for x1, y1, x2, y2 in edges:
                to_edges = np.minimum(to_edges, _segment_segment_distance(ax, ay, bx, by, x1, y1, x2, y2))
            # no boundary crossing: the segment is inside iff an endpoint is
            inside = (to_edges == 0.0) | shapely.intersects_xy(shape, ax, ay)
            clearance = np.minimum(clearance, np.where(inside, 0.0, np.maximum(to_edges - r, 0.0)))
            for s in DEPTH_SAMPLES:
                px, py = ax + s * (bx - ax), ay + s * (by - ay)
                boundary = np.full(ax.shape, np.inf)
                for x1, y1, x2, y2 in edges:
                    boundary = np.minimum(boundary, _point_segment_distance(px, py, x1, y1, x2, y2))
                point_inside = shapely.intersects_xy(shape, px, py)
                depth = np.maximum(depth, np.where(point_inside, boundary, -boundary) + r)
        return clearance, depth


def face_components(mask: np.ndarray, wraps=None) -> np.ndarray:
    """Face-connected components of a boolean array (0 = not in mask); the axes whose ``wraps``
    entry is true wrap around (default: every axis, the torus)."""
    wraps = [True] * mask.ndim if wraps is None else wraps
    labels, count = ndimage.label(mask, structure=ndimage.generate_binary_structure(mask.ndim, 1))
    pairs = [np.zeros((0, 2), dtype=labels.dtype)]
    pairs += [np.stack([np.take(labels, 0, axis=a).ravel(), np.take(labels, -1, axis=a).ravel()], axis=1)
              for a in range(mask.ndim) if wraps[a]]
    pairs = np.concatenate(pairs)
    pairs = pairs[(pairs[:, 0] > 0) & (pairs[:, 1] > 0)]
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(count + 1, count + 1))
    _, merged = connected_components(graph, directed=False)
    root = merged + 1
    root[0] = 0
    return root[labels]


# ---- the whole-torus grid, compiled: one byte per cell, so 3R at 1 degree (4.7e7 cells) and 4R at
# about 2 degrees fit in memory; the start's components are flood-filled rather than labelled ----

BLOCKED, FREE, REACHING, MAY_REACH, SEEN_FREE, SEEN_OPEN = 1, 2, 4, 8, 16, 32


@numba.njit(cache=True, inline="always")
def _nb_point_segment_distance(px, py, ax, ay, bx, by):
    abx, aby = bx - ax, by - ay
    length2 = abx * abx + aby * aby
    t = ((px - ax) * abx + (py - ay) * aby) / length2 if length2 > 0.0 else 0.0
    t = min(1.0, max(0.0, t))
    return math.hypot(px - ax - t * abx, py - ay - t * aby)


@numba.njit(cache=True, inline="always")
def _nb_segment_segment_distance(ax, ay, bx, by, cx, cy, dx, dy):
    o1 = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)
    o2 = (bx - ax) * (dy - ay) - (by - ay) * (dx - ax)
    o3 = (dx - cx) * (ay - cy) - (dy - cy) * (ax - cx)
    o4 = (dx - cx) * (by - cy) - (dy - cy) * (bx - cx)
    if o1 * o2 < 0.0 and o3 * o4 < 0.0:
        return 0.0
    return min(min(_nb_point_segment_distance(ax, ay, cx, cy, dx, dy),
                   _nb_point_segment_distance(bx, by, cx, cy, dx, dy)),
               min(_nb_point_segment_distance(cx, cy, ax, ay, bx, by),
                   _nb_point_segment_distance(dx, dy, ax, ay, bx, by)))


@numba.njit(cache=True, inline="always")
def _nb_inside(px, py, edges, first, last):
    """Even-odd crossings over all the rings of one polygon (shell and holes): inside the region.
    Only points within rounding of the boundary can be misjudged, where the boundary distance,
    and so the misjudged depth, is within rounding of 0. (Written apart from the OMPL peer's
    compiled predicate, which completeness.py holds the oracle against: they share no code.)"""
    inside = False
    for e in range(first, last):
        x1, y1, x2, y2 = edges[e, 0], edges[e, 1], edges[e, 2], edges[e, 3]
        if (y1 > py) != (y2 > py) and px < x1 + (py - y1) * (x2 - x1) / (y2 - y1):
            inside = not inside
    return inside


@numba.njit(cache=True, inline="always")
def _nb_polygon_depth(px, py, edges, first, last, radius):
    """How deep the point lies in one polygon grown by ``radius`` (its distance to the boundary,
    signed: negative outside)."""
    boundary = np.inf
    for e in range(first, last):
        boundary = min(boundary, _nb_point_segment_distance(px, py, edges[e, 0], edges[e, 1], edges[e, 2], edges[e, 3]))
    return (boundary if _nb_inside(px, py, edges, first, last) else -boundary) + radius


@numba.njit(cache=True)
def _nb_segment_status(ax, ay, bx, by, bound, circles, near_circles, circle_count, edges, polygon_edges,
                       near_polygons, polygon_count, radius, samples):
    """BLOCKED when some point of the segment lies deeper than ``bound`` in a grown obstacle (a
    lower bound on the depth for polygons), FREE when its clearance exceeds ``bound``, else 0."""
    free = True
    for i in range(circle_count):
        c = near_circles[i]
        signed = _nb_point_segment_distance(circles[c, 0], circles[c, 1], ax, ay, bx, by) - circles[c, 2]
        if -signed > bound:      # exact depth: the point nearest the centre is deepest
            return BLOCKED
        if signed <= bound:
            free = False
    for i in range(polygon_count):
        p = near_polygons[i]
        first, last = polygon_edges[p], polygon_edges[p + 1]
        for s in samples:
            px, py = ax + s * (bx - ax), ay + s * (by - ay)
            if _nb_polygon_depth(px, py, edges, first, last, radius) > bound:
                return BLOCKED
        if free:
            to_edges = np.inf
            for e in range(first, last):
                to_edges = min(to_edges, _nb_segment_segment_distance(ax, ay, bx, by, edges[e, 0], edges[e, 1],
                                                                      edges[e, 2], edges[e, 3]))
            # no boundary crossing: the segment is inside iff an endpoint is
            inside = to_edges == 0.0 or _nb_inside(ax, ay, edges, first, last)
            if inside or to_edges - radius <= bound:
                free = False
    return FREE if free else 0


@numba.njit(cache=True)
def _nb_link(status, pivot_x, pivot_y, phi, centres, length, bound, last, goal_x, goal_y, reach_below,
             may_reach_upto, circles, edges, polygon_edges, polygon_discs, radius, samples):
    """Link k over the cells of joints 1..k+1: ``status`` (cells of joints 1..k) gains one axis.
    Obstacles that no segment from this pivot can come within ``bound`` of are skipped: they
    leave the cell free and not blocked. The last link also marks the goal bits."""
    N = centres.size
    cos_c, sin_c = np.cos(centres), np.sin(centres)
    out = np.empty(status.size * N, dtype=np.uint8)
    size = 1 if last else out.size
    next_x, next_y, next_phi = np.empty(size), np.empty(size), np.empty(size)
    near_circles = np.empty(circles.shape[0], dtype=np.int64)
    near_polygons = np.empty(polygon_discs.shape[0], dtype=np.int64)
    for p in range(status.size):
        x, y = pivot_x[p], pivot_y[p]
        circle_count = 0
        for c in range(circles.shape[0]):
            if math.hypot(circles[c, 0] - x, circles[c, 1] - y) - circles[c, 2] <= length + bound:
                near_circles[circle_count] = c
                circle_count += 1
        polygon_count = 0
        for q in range(polygon_discs.shape[0]):
            if math.hypot(polygon_discs[q, 0] - x, polygon_discs[q, 1] - y) - polygon_discs[q, 2] - radius \
                    <= length + bound:
                near_polygons[polygon_count] = q
                polygon_count += 1
        cp, sp = math.cos(phi[p]), math.sin(phi[p])
        for j in range(N):
            cell = p * N + j
            c, s = cp * cos_c[j] - sp * sin_c[j], sp * cos_c[j] + cp * sin_c[j]
            bx, by = x + length * c, y + length * s
            if not last:
                next_x[cell], next_y[cell], next_phi[cell] = bx, by, phi[p] + centres[j]
            if status[p] & BLOCKED:
                out[cell] = BLOCKED   # blocked by an earlier link whatever this one does
                continue
            here = _nb_segment_status(x, y, bx, by, bound, circles, near_circles, circle_count, edges,
                                      polygon_edges, near_polygons, polygon_count, radius, samples)
            value = here if here == BLOCKED else (status[p] & here)
            if last and value != BLOCKED:
                goal_distance = math.hypot(bx - goal_x, by - goal_y)
                if value & FREE and goal_distance < reach_below:
                    value |= REACHING
                if goal_distance <= may_reach_upto:
                    value |= MAY_REACH
            out[cell] = value
    return out, next_x, next_y, next_phi


@numba.njit(cache=True)
def _nb_component_holds(status, n, N, start, member_bit, member_when_set, target_bit, seen_bit):
    """Whether the face-connected component (wrapping on every axis) of ``start`` among the cells
    whose ``member_bit`` is set (or clear, per ``member_when_set``) holds a cell with
    ``target_bit``; a depth-first flood fill that stops at the first such cell."""
    stack = np.empty(1 << 16, dtype=np.int64)
    stack[0] = start
    top = 1
    status[start] |= seen_bit
    while top:
        top -= 1
        cell = stack[top]
        if status[cell] & target_bit:
            return True
        stride = 1
        for axis in range(n - 1, -1, -1):
            coordinate = (cell // stride) % N
            for step in (-1, 1):
                moved = (coordinate + step) % N
                other = cell + (moved - coordinate) * stride
                value = status[other]
                if value & seen_bit or ((value & member_bit) != 0) != member_when_set:
                    continue
                status[other] = value | seen_bit
                if top == stack.size:
                    grown = np.empty(2 * stack.size, dtype=np.int64)
                    grown[:top] = stack
                    stack = grown
                stack[top] = other
                top += 1
            stride *= N
    return False


def _compiled_obstacles(obstacles, link_radius: float):
    """Circles as (x, y, radius grown by the link radius); polygons as all their rings' edges
    (x1, y1, x2, y2), each polygon's first edge, and a disc holding each polygon."""
    circles = np.array([(*o.center, o.radius + link_radius) for o in obstacles if hasattr(o, "radius")],
                       dtype=float).reshape(-1, 3)
    edges, polygon_edges, discs = [np.zeros((0, 4))], [0], []
    for o in obstacles:
        if hasattr(o, "shell"):
            rings = [np.asarray(ring, dtype=float) for ring in (o.shell, *o.holes)]
            for ring in rings:
                closed = np.vstack([ring, ring[:1]]) if not np.array_equal(ring[0], ring[-1]) else ring
                edges.append(np.hstack([closed[:-1], closed[1:]]))
            polygon_edges.append(polygon_edges[-1] + sum(len(e) for e in edges[len(edges) - len(rings):]))
            shell = rings[0]
            centre = shell.mean(axis=0)
            discs.append((*centre, np.hypot(*(shell - centre).T).max()))
    return (circles, np.vstack(edges), np.asarray(polygon_edges, dtype=np.int64),
            np.array(discs, dtype=float).reshape(-1, 3))


def _cell_status(scenario, cells_per_joint: int) -> np.ndarray:
    """The flat (C order, axis i = joint i) uint8 status of every cell: BLOCKED, FREE, REACHING
    (free, and the centre's tip within the tolerance, with a margin), MAY_REACH (the tip of some
    configuration of the cell may be within the tolerance)."""
    arm, query = scenario.scene.arm, scenario.query
    lengths = np.asarray(arm.link_lengths, dtype=float)
    n, N = len(lengths), cells_per_joint
    h = math.pi / N
    centres = -math.pi + (np.arange(N) + 0.5) * 2 * h
    circles, edges, polygon_edges, discs = _compiled_obstacles(scenario.scene.obstacles, arm.link_radius)
    tip_bound = h * sum(lengths[i:].sum() for i in range(n))
    status = np.full(1, FREE, dtype=np.uint8)
    pivot_x, pivot_y, phi = np.zeros(1), np.zeros(1), np.zeros(1)
    for k in range(n):
        bound = h * sum(lengths[i:k + 1].sum() for i in range(k + 1))
        status, pivot_x, pivot_y, phi = _nb_link(
            status, pivot_x, pivot_y, phi, centres, lengths[k], bound + MARGIN,
            k == n - 1, float(query.goal[0]), float(query.goal[1]), query.goal_tolerance - MARGIN,
            query.goal_tolerance + tip_bound + MARGIN, circles, edges, polygon_edges, discs,
            float(arm.link_radius), DEPTH_SAMPLES)
    return status


def classify_cells(scenario, cells_per_joint: int):
    """(blocked, free, reaching, may_reach) boolean arrays over the whole grid, axis i = joint i."""
    status = _cell_status(scenario, cells_per_joint).reshape((cells_per_joint,) * scenario.scene.arm.n)
    return tuple((status & bit) != 0 for bit in (BLOCKED, FREE, REACHING, MAY_REACH))


def decide(scenario, cells_per_joint: int = 160) -> str | None:
    """"feasible", "infeasible" or None (undecided at this grid, or joint limits)."""
    arm, query = scenario.scene.arm, scenario.query
    if any(limit is not None for limit in arm.joint_limits):
        return None
    n, N = arm.n, cells_per_joint
    status = _cell_status(scenario, N)
    return verdict(status, n, N, query.start)


def verdict(status: np.ndarray, n: int, N: int, start) -> str | None:
    """The answer the cells' status bits give for the configuration ``start``: "feasible" when
    the start's component of certainly free cells holds one reaching the goal, "infeasible"
    when its component of not-certainly-blocked cells holds none that may, else None."""
    cell = int(np.ravel_multi_index(
        tuple(int(((q + math.pi) % (2 * math.pi)) // (2 * math.pi / N)) % N for q in start), (N,) * n))
    if status[cell] & FREE and _nb_component_holds(status, n, N, cell, FREE, True, REACHING, SEEN_FREE):
        return "feasible"
    if status[cell] & BLOCKED:
        return None   # the start is checked free elsewhere; a blocked cell here is rounding
    if not _nb_component_holds(status, n, N, cell, BLOCKED, False, MAY_REACH, SEEN_OPEN):
        return "infeasible"
    return None


def _goal_cells(scenario, N: int) -> tuple[np.ndarray, np.ndarray]:
    """(reaching, may_reach) over the flat grid for a pose or joint goal (numpy, no planner code):
    ``reaching`` where the closed cell holds a configuration satisfying the goal (the straight
    motion from the cell's centre to it stays in the convex cell, free when the cell is certainly
    free), ``may_reach`` where some configuration of the closed cell may satisfy it.

    Joint goal: the target configuration's cell reaches; the closed cell [c - h, c + h] meeting
    [target - t, target + t] on every joint (modulo 2 pi) may reach.
    Pose goal (3R only for ``reaching``): the cells of the pose's two exact solutions (the 2R
    inverse kinematics of links 1-2 to the wrist, then q3 = theta - q1 - q2) reach; inside a cell
    the tip moves by at most b_n = h sum_i (l_i + .. + l_n) and the last link's angle by n h, so
    a cell may reach when its centre's tip is within t + b_n and its angle within a + n h."""
    arm, query = scenario.scene.arm, scenario.query
    lengths = np.asarray(arm.link_lengths, dtype=float)
    n, h = len(lengths), math.pi / N
    centres = -math.pi + (np.arange(N) + 0.5) * 2 * h
    grids = np.meshgrid(*([centres] * n), indexing="ij")
    q = np.stack([g.ravel() for g in grids], axis=1)

    def wrap(x):
        return (x + math.pi) % (2 * math.pi) - math.pi

    def cell_index(configuration):
        return int(np.ravel_multi_index(tuple(int(((v + math.pi) % (2 * math.pi)) // (2 * h)) % N
                                              for v in configuration), (N,) * n))

    reaching = np.zeros(len(q), dtype=bool)
    if query.kind == "joints":
        distance = np.abs(wrap(q - np.asarray(query.goal_joints)))
        reaching[cell_index(query.goal_joints)] = True
        return reaching, (distance <= query.goal_joint_tolerance + h + MARGIN).all(axis=1)
    if n == 3:
        theta = query.goal_theta
        wrist = np.asarray(query.goal) - lengths[2] * np.array([math.cos(theta), math.sin(theta)])
        cosine = (wrist @ wrist - lengths[0] ** 2 - lengths[1] ** 2) / (2 * lengths[0] * lengths[1])
        if abs(cosine) <= 1:
            for q2 in (math.acos(cosine), -math.acos(cosine)):
                q1 = math.atan2(wrist[1], wrist[0]) - math.atan2(lengths[1] * math.sin(q2),
                                                                  lengths[0] + lengths[1] * math.cos(q2))
                reaching[cell_index((q1, q2, theta - q1 - q2))] = True
    phi = np.cumsum(q, axis=1)
    tip = np.stack([(lengths * np.cos(phi)).sum(axis=1), (lengths * np.sin(phi)).sum(axis=1)], axis=1)
    tip_distance = np.hypot(*(tip - np.asarray(query.goal)).T)
    angle = np.abs(wrap(phi[:, -1] - query.goal_theta))
    tip_bound = h * sum(lengths[i:].sum() for i in range(n))
    may = ((tip_distance <= query.goal_tolerance + tip_bound + MARGIN)
           & (angle <= query.goal_orientation_tolerance + n * h + MARGIN))
    return reaching, may


def decide_goal(scenario, cells_per_joint: int = 128) -> str | None:
    """``decide`` for a pose or a joint goal (``Query.kind``): is the goal set in the start's
    component? "feasible" when a face-connected path of certainly free cells joins the start's
    cell to a free cell whose centre satisfies the goal; "infeasible" when the start's component
    of not-certainly-blocked cells holds no cell that may; None otherwise and with joint limits."""
    arm, query = scenario.scene.arm, scenario.query
    if query.kind == "point":
        return decide(scenario, cells_per_joint)
    if any(limit is not None for limit in arm.joint_limits):
        return None
    n, N = arm.n, cells_per_joint
    from fibration_ros.core.scenario_file import Scenario
    relaxed = Scenario(scenario.name, scenario.scene, query.tip_relaxation(arm))   # the tip bits are replaced below
    status = _cell_status(relaxed, N) & np.uint8(BLOCKED | FREE)
    reaching, may = _goal_cells(scenario, N)
    status |= np.where(reaching & ((status & FREE) != 0), REACHING, 0).astype(np.uint8)
    status |= np.where(may & ((status & BLOCKED) == 0), MAY_REACH, 0).astype(np.uint8)
    return verdict(status, n, N, query.start)


# ---- seeded 3R scenes for the tests (and benchmarks) that hold the planner against the oracle ----

def _scenario(name, lengths, obstacles, start, goal, tolerance=0.02):
    from fibration_ros.core.scenario_file import Scenario
    from fibration_ros.core.scene import Arm, Circle, Query, Scene
    circles = tuple(Circle(tuple(map(float, c)), float(r)) for c, r in obstacles)
    return Scenario(name, Scene(Arm(tuple(map(float, lengths))), circles),
                    Query(tuple(map(float, start)), tuple(map(float, goal)), tolerance))


def _direction(angle):
    return np.array([math.cos(angle), math.sin(angle)])


def _joints(lengths, q):
    phi = np.cumsum(q)
    steps = np.asarray(lengths)[:, None] * np.stack([np.cos(phi), np.sin(phi)], axis=1)
    return np.vstack([np.zeros(2), np.cumsum(steps, axis=0)]), phi


def _arm_clearance(lengths, q, obstacles):
    points, _ = _joints(lengths, q)
    return min(float(_point_segment_distance(c[0], c[1], *points[k], *points[k + 1])) - r
               for c, r in obstacles for k in range(len(lengths)))


def _posts_beside(pivot, angle, rng, distances, gap=(0.02, 0.06), radius=(0.06, 0.12)):
    """Two posts either side of the ray pivot -> angle, at the given distances along it."""
    posts = []
    for distance in distances:
        for side in (1.0, -1.0):
            r = rng.uniform(*radius)
            offset = r + rng.uniform(*gap)
            posts.append((pivot + distance * _direction(angle) + side * offset * _direction(angle + math.pi / 2), r))
    return posts


def generated_scene(family: str, seed: int, n: int = 3):
    """A seeded nR scene of the family "caged_link", "trapped_arm" or "cluttered", or None when the
    draw gives no valid query (start colliding, goal inside an obstacle or out of reach)."""
    rng = np.random.default_rng(seed)
    lengths = rng.uniform(0.7, 1.0, n) * (3 / n)  # every arm about as long as the 3R ones
    start = rng.uniform(-math.pi, math.pi, n)
    points, phi = _joints(lengths, start)
    if family == "caged_link":
        # links 1..n-1 hemmed in near their ends, link n caged between posts beside its pivot;
        # the goal on the far side of link n's pivot
        obstacles = []
        for k in range(n - 1):
            obstacles += _posts_beside(points[k], phi[k], rng, [0.8 * lengths[k]])
        obstacles += _posts_beside(points[-2], phi[-1], rng, [rng.uniform(0.25, 0.4) * (3 / n)])
        goal = points[-2] + lengths[-1] * rng.uniform(0.6, 1.0) * _direction(phi[-1] + math.pi + rng.uniform(-0.6, 0.6))
    elif family == "trapped_arm":
        obstacles = []
        for k in range(n):
            obstacles += _posts_beside(points[k], phi[k], rng, [rng.uniform(0.3, 0.9) * lengths[k]],
                                       gap=(0.02, 0.1))
        goal = _direction(rng.uniform(-math.pi, math.pi)) * rng.uniform(0.3, 0.95) * lengths.sum()
    elif family == "cluttered":
        obstacles = [(_direction(rng.uniform(-math.pi, math.pi)) * rng.uniform(0.4, 0.95) * lengths.sum(),
                      rng.uniform(0.08, 0.25)) for _ in range(int(rng.integers(8, 15)))]
        goal = _direction(rng.uniform(-math.pi, math.pi)) * rng.uniform(0.3, 0.95) * lengths.sum()
    else:
        raise ValueError(f"unknown scene family {family!r}")
    tolerance = 0.02
    obstacles = [(c, r) for c, r in obstacles if np.linalg.norm(c) > r + 0.05]   # the base stays free
    if (_arm_clearance(lengths, start, obstacles) < 0.01
            or any(np.linalg.norm(goal - c) <= r + tolerance for c, r in obstacles)
            or np.linalg.norm(goal) > lengths.sum() - tolerance):
        return None
    return _scenario(f"{family}_{n}r_{seed}", lengths, obstacles, start, goal, tolerance)


def generated_scenes(family: str, count: int, first_seed: int = 0, n: int = 3):
    """The first ``count`` valid scenes of a family, from seeds first_seed, first_seed + 1, ..."""
    from oracles.hard_scenes import first_valid
    return first_valid(lambda seed: generated_scene(family, seed, n), count, first_seed)


def main(argv=None) -> int:
    """Sweep the generated families: oracle answer vs the planner's, with counts."""
    import argparse
    import time
    from fibration_ros.planner import FibrationPlanner
    parser = argparse.ArgumentParser(description=main.__doc__)
    parser.add_argument("--count", type=int, default=10, help="scenes per family (10)")
    parser.add_argument("--cells", type=int, default=120, help="oracle cells per joint (120)")
    parser.add_argument("--budget", type=float, default=10.0, help="planner time budget, s (10)")
    parser.add_argument("--links", type=int, default=3, help="n of the nR arms (3)")
    args = parser.parse_args(argv)
    totals: dict[tuple, int] = {}
    for family in ("caged_link", "trapped_arm", "cluttered"):
        for scenario in generated_scenes(family, args.count, n=args.links):
            began = time.perf_counter()
            oracle = decide(scenario, args.cells)
            oracle_seconds = time.perf_counter() - began
            result = FibrationPlanner(scenario.scene).plan(scenario.query, time_budget=args.budget)
            planner = result.status.value
            verdict = ("CONTRADICTION" if oracle and planner not in (oracle, "unknown") else
                       "agree" if oracle == planner else "planner only" if oracle is None and planner != "unknown"
                       else "oracle only" if planner == "unknown" and oracle else "neither")
            totals[verdict] = totals.get(verdict, 0) + 1
            print(f"{scenario.name:16s} oracle {str(oracle):10s} {oracle_seconds:5.2f} s   planner {planner:10s} "
                  f"{result.stats['time_s']['total']:5.2f} s   {verdict}", flush=True)
    print(totals)
    return 1 if "CONTRADICTION" in totals else 0


if __name__ == "__main__":
    raise SystemExit(main())
