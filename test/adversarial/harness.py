"""Adversarial scene generators and independent referees for the planner's answers.

Nothing here imports the planner's geometry, stages or checker: the referees are
- ``check_answer``: a "feasible" answer's published points (the timed trajectory) pass the
  independent checker (dense exact sampling plus conservative advancement of every straight
  motion), every point lies in the joint-limit box (so does every straight motion: the box is
  convex), the timed velocities and accelerations keep to their limits and agree with the
  positions; an "infeasible" answer is held against a witness (the generator's own motion,
  checked by the independent checker) or a limit-aware grid oracle over the whole configuration
  space (``box_oracle``, the torus oracle's cell rules on intervals as well as circles);
- the witness generators build a scene AROUND a motion: obstacles (circles, notched star
  polygons with pockets) are sized so their distance to every link along the motion is the link
  radius plus a small gap (down to 1e-4 m), joint limits are drawn tight around the motion
  (the start exactly on a limit, limits near +-pi, wider than 2 pi), so the problem is feasible
  by construction and any "infeasible" is a wrong proof.
"""
from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np
import shapely

HERE = Path(__file__).resolve().parent

from fibration_ros.core.scenario_file import Scenario  # noqa: E402
from fibration_ros.core.scene import Arm, Circle, PolygonObstacle, Query, Scene  # noqa: E402
from oracles.independent_checker import check_trajectory, joint_positions  # noqa: E402
from oracles.torus_oracle import _Obstacles, face_components  # noqa: E402  (the oracle's own geometry and labelling)

MARGIN = 1e-9


# ---- the referee --------------------------------------------------------------------------
def check_feasible(scenario: Scenario, result, max_velocity=1.0, max_acceleration=2.0) -> str | None:
    """None when the trajectory is right, else what is wrong."""
    scene, query = scenario.scene, scenario.query
    trajectory = result.trajectory
    if trajectory is None:
        return "feasible without a trajectory"
    q = np.asarray(trajectory.positions, dtype=float)
    report = check_trajectory(scene, query, q)
    if not report.ok:
        return f"independent checker: {report.detail}"
    arm = scene.arm
    lower, upper = arm.lower, arm.upper
    if np.any(q < lower - 1e-12) or np.any(q > upper + 1e-12):
        bad = np.argwhere((q < lower - 1e-12) | (q > upper + 1e-12))[0]
        return f"point {bad[0]} joint {bad[1] + 1} = {q[bad[0], bad[1]]} outside [{lower[bad[1]]}, {upper[bad[1]]}]"
    t = np.asarray(trajectory.time_from_start, dtype=float)
    v = np.asarray(trajectory.velocities, dtype=float)
    if len(t) != len(q) or np.any(np.diff(t) <= 0):
        return "times not strictly increasing"
    if np.abs(v).max(initial=0) > max_velocity * (1 + 1e-6):
        return f"velocity {np.abs(v).max()} over {max_velocity}"
    if trajectory.accelerations is not None:
        a = np.asarray(trajectory.accelerations, dtype=float)
        if np.abs(a).max(initial=0) > max_acceleration * (1 + 1e-6):
            return f"acceleration {np.abs(a).max()} over {max_acceleration}"
        # positions agree with the reported motion: |dq| <= max speed x dt, and, with the
        # acceleration bound, the kinematic identity across each interval
        dt = np.diff(t)[:, None]
        dq = np.diff(q, axis=0)
        if np.any(np.abs(dq) > max_velocity * dt * (1 + 1e-6) + 1e-9):
            return "positions move faster than the velocity limit between samples"
        predicted = v[:-1] * dt + 0.5 * a[:-1] * dt ** 2
        error = np.abs(predicted - dq) - max_acceleration * dt ** 2 - 1e-9
        if np.any(error > 0):
            return f"positions disagree with velocities/accelerations by {error.max():.3g}"
    if not np.allclose(q[0], query.start, atol=1e-9):
        return "first point is not the start"
    if np.abs(v[0]).max() > 1e-9 or np.abs(v[-1]).max() > 1e-9:
        return "not at rest at the ends"
    return None


# ---- a limit-aware grid oracle ---------------------------------------------------------------
def _axes(arm: Arm, cells: int):
    """Per joint: (centres, half width, wraps, lower edge)."""
    axes = []
    for limit in arm.joint_limits:
        if limit is None:
            step = 2 * math.pi / cells
            axes.append((-math.pi + (np.arange(cells) + 0.5) * step, step / 2, True, -math.pi))
        else:
            lower, upper = limit
            count = max(1, math.ceil((upper - lower) / (2 * math.pi / cells)))
            step = (upper - lower) / count
            axes.append((lower + (np.arange(count) + 0.5) * step, step / 2, False, lower))
    return axes


def box_oracle(scenario: Scenario, cells: int = 64) -> str | None:
    """"feasible" / "infeasible" / None over the joint box (circles for continuous joints,
    intervals for limited ones); the torus oracle's rules with per-joint half widths."""
    arm, query = scenario.scene.arm, scenario.query
    lengths = np.asarray(arm.link_lengths, dtype=float)
    n = arm.n
    axes = _axes(arm, cells)
    shape = tuple(len(a[0]) for a in axes)
    obstacles = _Obstacles(scenario.scene.obstacles, arm.link_radius)
    blocked = np.zeros(shape, dtype=bool)
    free = np.ones(shape, dtype=bool)
    px, py, orientation = np.zeros(()), np.zeros(()), np.zeros(())
    halves = [a[1] for a in axes]
    for k in range(n):
        orientation = orientation[..., None] + axes[k][0]
        ax, ay = (np.broadcast_to(p[..., None], orientation.shape) for p in (px, py))
        bx, by = ax + lengths[k] * np.cos(orientation), ay + lengths[k] * np.sin(orientation)
        bound = sum(halves[i] * lengths[i:k + 1].sum() for i in range(k + 1))
        clearance, depth = obstacles.clearance_and_depth(ax, ay, bx, by)
        reshape = orientation.shape + (1,) * (n - k - 1)
        blocked |= (depth > bound + MARGIN).reshape(reshape)
        free &= (clearance > bound + MARGIN).reshape(reshape)
        px, py = bx, by
    tip_bound = sum(halves[i] * lengths[i:].sum() for i in range(n))
    goal_distance = np.hypot(px - query.goal[0], py - query.goal[1])
    start = []
    for (centres, half, wrap, low), q in zip(axes, query.start):
        step = 2 * half
        index = int(((q - low) % (2 * math.pi)) // step) % len(centres) if wrap else \
            int(np.clip((q - low) // step, 0, len(centres) - 1))
        start.append(index)
    start = tuple(start)
    wraps = [a[2] for a in axes]
    if free[start]:
        comps = face_components(free, wraps)
        if (comps[free & (goal_distance < query.goal_tolerance - MARGIN)] == comps[start]).any():
            return "feasible"
    if blocked[start]:
        return None
    comps = face_components(~blocked, wraps)
    may = ~blocked & (goal_distance <= query.goal_tolerance + tip_bound + MARGIN)
    return None if (comps[may] == comps[start]).any() else "infeasible"


# ---- witness-built scenes ---------------------------------------------------------------------
def _dense(waypoints, step=0.01):
    pieces = [waypoints[:1]]
    for a, b in zip(waypoints[:-1], waypoints[1:]):
        count = max(1, math.ceil(np.abs(b - a).max() / step))
        pieces.append(a + (np.arange(1, count + 1)[:, None] / count) * (b - a))
    return np.vstack(pieces)


def _swept(lengths, motion):
    points = joint_positions(lengths, motion)            # (T, n+1, 2)
    segments = np.concatenate([points[:, :-1], points[:, 1:]], axis=2).reshape(-1, 4)
    return shapely.linestrings(segments.reshape(-1, 2, 2))


def _distance(lines, geometry) -> float:
    return float(shapely.distance(lines, geometry).min())


def _star(rng, centre, size, notched: bool):
    count = int(rng.integers(5, 12))
    angles = np.sort(rng.uniform(0, 2 * math.pi, count))
    radii = size * rng.uniform(0.5, 1.0, count)
    if notched:   # deep and shallow pockets between spikes
        radii[::2] *= rng.choice([0.15, 0.5, 0.97, 0.995], size=len(radii[::2]))
    return np.asarray(centre) + radii[:, None] * np.stack([np.cos(angles), np.sin(angles)], axis=1)


def witness_scene(seed: int, n: int, *, radius=None, limits: str = "none", polygons: float = 0.5,
                  obstacles: int = 8, gap=(1e-4, 3e-2), turn: float = 1.5, pieces: int = 2,
                  snapped: bool = False):
    """(scenario, witness positions) or None. The witness is a feasible motion by construction
    (its last tip is the goal) and is re-checked by the independent checker."""
    rng = np.random.default_rng(seed)
    lengths = rng.uniform(0.4, 1.0, n) * (3.0 / n)
    radius = float(rng.choice([0.0, 0.02, 0.05, 0.1])) if radius is None else radius
    start = rng.uniform(-math.pi, math.pi, n)
    if snapped:
        # tips on lattice lines (lengths multiples of 0.04, the default cell and a multiple of the
        # coarse ones' halves) and every link on a fiber-bin edge (angles multiples of pi / 2)
        lengths = np.maximum(1, np.round(lengths / 0.04)) * 0.04
        start = rng.integers(-2, 2, n) * (math.pi / 2)
    waypoints = [start]
    for _ in range(pieces):
        waypoints.append(waypoints[-1] + rng.uniform(-turn, turn, n))
    waypoints = np.asarray(waypoints)
    motion = _dense(waypoints, 0.01)
    reach = np.asarray(lengths)[::-1].cumsum()[::-1]
    sampling = float((np.abs(np.diff(motion, axis=0)) @ reach).max()) / 2   # true sweep within this
    swept = _swept(lengths, motion)
    total = lengths.sum()
    obstacle_list = []
    for index in range(obstacles):
        centre = rng.uniform(-1.2 * total, 1.2 * total, 2)
        clearance = _distance(swept, shapely.Point(centre))
        want = radius + sampling + rng.uniform(*gap) * (10 ** rng.uniform(-1, 0))
        if clearance - want < 0.02:
            continue
        if rng.random() < polygons:
            shell = _star(rng, centre, rng.uniform(1.0, 3.0) * (clearance - want), rng.random() < 0.6)
            poly = shapely.Polygon(shell)
            if not poly.is_valid:
                continue
            low, high = 0.0, 1.0
            # only the swept segments that can come near the polygon matter
            near = swept[shapely.distance(swept, shapely.Point(centre)) <= clearance + 3.1 * (clearance - want) + 0.5]
            def scaled(s):
                return shapely.Polygon(np.asarray(centre) + s * (shell - centre))
            if _distance(near, scaled(1.0)) >= want:
                low = 1.0
            else:
                for _ in range(25):
                    mid = 0.5 * (low + high)
                    if _distance(near, scaled(mid)) >= want:
                        low = mid
                    else:
                        high = mid
            if low <= 0.05:
                continue
            shell = np.asarray(centre) + low * (shell - centre)
            obstacle_list.append(PolygonObstacle(tuple(map(tuple, shell.tolist())), (), f"p{index}"))
        else:
            obstacle_list.append(Circle(tuple(centre.tolist()), clearance - want, f"c{index}"))
    joint_limits = [None] * n
    if limits != "none":
        low, high = motion.min(axis=0), motion.max(axis=0)
        for j in range(n):
            if rng.random() < (0.3 if limits == "some" else 0.8):
                continue
            kind = rng.choice(["tight", "start_on", "wide", "beyond"])
            lo = low[j] - (0.0 if kind == "tight" else rng.uniform(0, 0.3))
            hi = high[j] + (0.0 if kind == "tight" else rng.uniform(0, 0.3))
            if kind == "start_on":
                lo = min(lo, start[j]) if start[j] > low[j] else start[j]
                if start[j] == high[j]:
                    hi = start[j]
            if kind == "beyond":
                lo, hi = lo - 3.5, hi + 3.5
            if hi - lo < 1e-6:
                hi = lo + 1e-6
            joint_limits[j] = (float(lo), float(hi))
    arm = Arm(tuple(map(float, lengths)), link_radius=radius, joint_limits=tuple(joint_limits))
    end = motion[-1]
    goal = joint_positions(lengths, end)[-1]
    tolerance = float(rng.choice([0.005, 0.02, 0.05]))
    scenario = Scenario(f"witness_{n}r_{limits}_{seed}", Scene(arm, tuple(obstacle_list)),
                        Query(tuple(map(float, start)), tuple(map(float, goal)), tolerance), expect="feasible")
    if not check_trajectory(scenario.scene, scenario.query, motion):
        return None
    return scenario, motion


# ---- scenario files ---------------------------------------------------------------------------
def scenario_yaml(scenario: Scenario, description: str = "") -> str:
    import yaml
    arm = scenario.scene.arm
    obstacles = []
    for o in scenario.scene.obstacles:
        if isinstance(o, Circle):
            obstacles.append({"circle": {"center": [float(v) for v in o.center], "radius": float(o.radius)}})
        else:
            entry = {"polygon": [[float(x), float(y)] for x, y in o.shell]}
            if o.holes:
                entry["holes"] = [[[float(x), float(y)] for x, y in h] for h in o.holes]
            obstacles.append(entry)
    data = {"name": scenario.name, "description": description or scenario.description,
            **({"expect": scenario.expect} if scenario.expect else {}),
            "robot": {"link_lengths": [float(v) for v in arm.link_lengths], "link_radius": float(arm.link_radius),
                      "joint_limits": [None if l is None else [float(l[0]), float(l[1])] for l in arm.joint_limits]},
            "obstacles": obstacles, "start": [float(v) for v in scenario.query.start],
            "goal": [float(v) for v in scenario.query.goal], "goal_tolerance": float(scenario.query.goal_tolerance)}
    return yaml.safe_dump(data, sort_keys=False)


# ---- random scenes for the grid oracle ------------------------------------------------------
def random_scene(seed: int, n: int, *, limits: str = "none", obstacles=(3, 9), near_base: bool = False):
    """A random nR scene (circles, notched polygons, thick links, optional limits), or None when
    the start collides. No answer is known: the grid oracle referees it."""
    rng = np.random.default_rng(seed)
    lengths = rng.uniform(0.5, 1.0, n) * (2.5 / n)
    radius = float(rng.choice([0.0, 0.03, 0.08, 0.15]))
    total = lengths.sum()
    obstacle_list = []
    for index in range(int(rng.integers(*obstacles))):
        distance = rng.uniform(0.25 if near_base else 0.4, 1.1) * total
        centre = distance * np.array([math.cos(a := rng.uniform(-math.pi, math.pi)), math.sin(a)])
        size = rng.uniform(0.05, 0.4)
        if rng.random() < 0.5:
            obstacle_list.append(Circle(tuple(centre.tolist()), float(size), f"c{index}"))
        else:
            shell = _star(rng, centre, size, rng.random() < 0.7)
            if shapely.Polygon(shell).is_valid:
                obstacle_list.append(PolygonObstacle(tuple(map(tuple, shell.tolist())), (), f"p{index}"))
    if near_base and rng.random() < 0.5:
        # an obstacle whose grown boundary passes within a hair of the base
        angle = rng.uniform(-math.pi, math.pi)
        size = rng.uniform(0.05, 0.3)
        gap = float(rng.choice([1e-3, 1e-6, 1e-9]))
        d = size + radius + gap
        obstacle_list.append(Circle((d * math.cos(angle), d * math.sin(angle)), float(size), "base_post"))
    joint_limits = [None] * n
    start = rng.uniform(-math.pi, math.pi, n)
    if limits != "none":
        for j in range(n):
            if rng.random() < 0.4:
                continue
            kind = rng.choice(["near_pi", "narrow", "start_on", "wide", "half"])
            if kind == "near_pi":
                lo, hi = -math.pi + rng.uniform(0, 0.05), math.pi - rng.uniform(0, 0.05)
            elif kind == "narrow":
                lo = start[j] - rng.uniform(0.05, 1.0)
                hi = start[j] + rng.uniform(0.05, 1.0)
            elif kind == "start_on":
                lo, hi = (start[j], start[j] + rng.uniform(0.5, 4)) if rng.random() < 0.5 else \
                    (start[j] - rng.uniform(0.5, 4), start[j])
            elif kind == "wide":
                lo, hi = start[j] - rng.uniform(3, 5), start[j] + rng.uniform(3, 5)
            else:
                lo, hi = (0.0, math.pi) if rng.random() < 0.5 else (-math.pi, 0.0)
                start[j] = rng.uniform(lo, hi)
            joint_limits[j] = (float(lo), float(hi))
    arm = Arm(tuple(map(float, lengths)), link_radius=radius, joint_limits=tuple(joint_limits))
    scene = Scene(arm, tuple(obstacle_list))
    obs = _Obstacles(scene.obstacles, radius)
    tolerance = float(rng.choice([0.01, 0.03, 0.08]))
    for _ in range(30):   # a goal not trivially refused: inside reach, its disk centre free
        goal = rng.uniform(-1, 1, 2) * total * 0.8
        clear = obs.clearance_and_depth(*(np.array([v]) for v in (*goal, *goal)))[0][0]
        if clear > tolerance and np.hypot(*goal) < total - tolerance:
            break
    query = Query(tuple(map(float, start)), tuple(map(float, goal)), tolerance)
    points = joint_positions(lengths, start)
    clearance, _ = obs.clearance_and_depth(points[:-1, 0], points[:-1, 1], points[1:, 0], points[1:, 1])
    if clearance.min() <= 1e-3:
        return None
    return Scenario(f"random_{n}r_{limits}{'_base' if near_base else ''}_{seed}", scene, query)


# ---- the stage sets hold every configuration of a collision-free motion ----------------------
def _closed_cells(lattice, point):
    """The lattice cells whose closed box holds ``point``."""
    x = (np.asarray(point) + lattice.half_extent) / lattice.cell
    options = []
    for v in x:
        f = math.floor(v)
        options.append({f, f - 1} if v - f < 1e-9 else ({f, f + 1} if f + 1 - v < 1e-9 else {f}))
    return [(r, c) for r in options[0] for c in options[1]]


def _closed_bins(phi, samples):
    step = 2 * math.pi / samples
    v = ((phi + math.pi) % (2 * math.pi)) / step
    f = math.floor(v)
    bins = {f % samples}
    if v - f < 1e-9:
        bins.add((f - 1) % samples)
    if f + 1 - v < 1e-9:
        bins.add((f + 1) % samples)
    return bins


def stage_violation(stages, lengths, motion) -> str | None:
    """None when every configuration of ``motion`` (collision-free, from the stages' start) has
    its tip of link m in R_mR and its (tip of link m-1, link m) pair in stage m's component."""
    points = joint_positions(lengths, motion)
    absolute = np.cumsum(motion, axis=1)
    for index in range(len(motion)):
        for m, stage in enumerate(stages, start=1):
            mask = stage.mask
            if not any(0 <= r < mask.shape[0] and 0 <= c < mask.shape[1] and mask[r, c]
                       for r, c in _closed_cells(stage.lattice, points[index, m])):
                return f"configuration {index} ({motion[index].round(4).tolist()}): tip of link {m} " \
                       f"{points[index, m].round(4).tolist()} is outside R_{m}R"
            if m >= 3 and stage.has_fiber_component and stage.certifiable:
                held = any(stage.fiber_component_holds((r, c), b)
                           for r, c in _closed_cells(stage.lattice, points[index, m - 1])
                           for b in _closed_bins(absolute[index, m - 1], stage.fiber_samples))
                if not held:
                    return f"configuration {index} ({motion[index].round(4).tolist()}): pair (tip of link " \
                           f"{m - 1}, link {m}) is outside stage {m}'s fiber component"
    return None


# ---- blocked orientations: a "blocked" (pivot, bin) has no free segment anywhere in it --------
def blocked_pair_violations(seed: int, samples_per_pair: int = 12, pivots: int = 200):
    """Random obstacles (notched polygons, circles), pivots near their vertices and edges, an
    erosion as the lift uses it; every (pivot, orientation) the planner's geometry calls blocked
    is sampled across its whole pivot disk and orientation bin with the independent segment
    distances. Returns (pairs checked, list of violations)."""
    from fibration_ros.stages.base_stage import ARC_MARGIN
    from fibration_ros.core.geometry import ObstacleGeometry
    from oracles.independent_checker import segment_distances
    rng = np.random.default_rng(seed)
    obstacle_list = []
    for index in range(int(rng.integers(1, 5))):
        centre = rng.uniform(-1, 1, 2)
        size = rng.uniform(0.1, 0.6)
        if rng.random() < 0.3:
            obstacle_list.append(Circle(tuple(centre.tolist()), float(size), f"c{index}"))
        else:
            shell = _star(rng, centre, size, True)
            if shapely.Polygon(shell).is_valid:
                obstacle_list.append(PolygonObstacle(tuple(map(tuple, shell.tolist())), (), f"p{index}"))
    if not obstacle_list:
        return 0, []
    radius = float(rng.choice([0.0, 0.02, 0.1, 0.3]))
    length = float(rng.uniform(0.1, 1.5))
    K = int(rng.choice([16, 32, 64]))
    cell = float(rng.choice([0.01, 0.04, 0.1]))
    pivot_radius = cell / math.sqrt(2)
    half_width = math.pi / K
    uncertainty = pivot_radius + length * half_width
    geometry = ObstacleGeometry(tuple(obstacle_list), radius - uncertainty)
    vertices = np.vstack([np.asarray(o.shell) for o in obstacle_list if isinstance(o, PolygonObstacle)] or
                         [np.zeros((0, 2))])
    candidates = [rng.uniform(-2, 2, (pivots, 2))]
    if len(vertices):
        picks = vertices[rng.integers(0, len(vertices), pivots)]
        candidates.append(picks + rng.normal(0, 0.3 * (radius + uncertainty) + 1e-3, picks.shape))
    points = np.vstack(candidates)
    blocked = geometry.blocked_orientations(points, length, K, arc_margin=ARC_MARGIN)
    p, k = np.nonzero(blocked)
    if not len(p):
        return 0, []
    phi = -math.pi + (k + 0.5) * (2 * math.pi / K)
    reps = samples_per_pair
    angle = rng.uniform(0, 2 * math.pi, (len(p), reps))
    rho = pivot_radius * np.sqrt(rng.uniform(0, 1, (len(p), reps)))
    rho[:, :4] = pivot_radius   # the disk's rim ...
    delta = rng.uniform(-half_width, half_width, (len(p), reps))
    delta[:, :4] = np.array([-1, 1, -1, 1]) * half_width   # ... and the bin's edges
    a = points[p][:, None] + rho[..., None] * np.stack([np.cos(angle), np.sin(angle)], axis=-1)
    direction = (phi[:, None] + delta)
    b = a + length * np.stack([np.cos(direction), np.sin(direction)], axis=-1)
    distance = segment_distances(tuple(obstacle_list), a.reshape(-1, 2), b.reshape(-1, 2)).reshape(len(p), reps)
    bad = np.argwhere(distance > radius + 1e-12)
    violations = [dict(pivot=points[p[i]].tolist(), bin=int(k[i]), samples=K, length=length, radius=radius,
                       cell=cell, free_segment=[a[i, j].tolist(), b[i, j].tolist()],
                       clearance=float(distance[i, j] - radius), obstacles=obstacle_list) for i, j in bad[:3]]
    return len(p), violations


def base_cell_violations(scenario: Scenario, grid: int, samples: int = 20000, seed: int = 0):
    """Free (q1, q2) configurations of links 1-2 (independent distances) whose base-stage cell is
    called blocked. Samples concentrate near contact, where a wrong 'blocked' would hide."""
    from fibration_ros.stages.base_stage import build_occupancy
    from oracles.independent_checker import segment_distances
    arm = scenario.scene.arm
    occupancy = build_occupancy(scenario.scene, grid)
    rng = np.random.default_rng(seed)
    low = np.where(arm.limited[:2], arm.lower[:2], -math.pi)
    high = np.where(arm.limited[:2], arm.upper[:2], math.pi)
    q = rng.uniform(low, high, (samples, 2))
    points = joint_positions(arm.link_lengths[:2], q)
    a, b = points[:, :-1].reshape(-1, 2), points[:, 1:].reshape(-1, 2)
    clearance = (segment_distances(scenario.scene, a, b) - arm.link_radius).reshape(samples, 2).min(axis=1)
    free = q[clearance > 1e-12]
    cells = np.array([occupancy.cell_of(*c) for c in free]).reshape(-1, 2)
    wrong = free[~occupancy.free[cells[:, 0], cells[:, 1]]] if len(cells) else free[:0]
    return len(free), wrong


# ---- timing: the published motion keeps to the limits and to the verified path ------------------
def timing_violation(seed: int) -> str | None:
    """A random path (collinear runs, repeated points, tiny and huge steps) through
    Trajectory.timed with per-joint limits (a jerk limit on some); None when every bound holds
    between the published points (under the cubic and the quintic interpolation, measured by
    the independent checker), the interpolated motion stays on the path and rests at every
    corner."""
    from fibration_ros.core.result import Trajectory
    from oracles.independent_checker import hermite_polynomials, interpolation_extremes
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 7))
    count = int(rng.integers(2, 30))
    steps = rng.normal(0, 1, (count - 1, n)) * rng.choice([1e-9, 1e-4, 0.05, 1.0, 10.0], (count - 1, 1))
    for i in range(1, count - 1):
        if rng.random() < 0.3:
            steps[i] = steps[i - 1] * rng.choice([0.0, 1e-12, 0.5, 2.0])   # collinear or repeated
    path = np.vstack([rng.uniform(-3, 3, n), rng.uniform(-3, 3, n) + np.cumsum(steps, axis=0)])
    velocity = rng.uniform(0.05, 3.0, n)
    if rng.random() < 0.3:
        velocity[rng.integers(0, n)] = np.inf
    acceleration = rng.uniform(0.05, 5.0, n)
    jerk = rng.uniform(0.5, 50.0, n) if rng.random() < 0.5 else None
    traj = Trajectory.timed([f"j{i}" for i in range(n)], path, velocity, acceleration, jerk)
    t, q, v, a = traj.time_from_start, traj.positions, traj.velocities, traj.accelerations
    if np.any(np.diff(t) <= 0):
        return "times not increasing"
    if len(t) > 1:
        peaks = interpolation_extremes(t, q, v, a)
        for name, limit in (("velocity", velocity), ("acceleration", acceleration), ("jerk", jerk)):
            if limit is not None and np.any(peaks[name] > limit):
                return f"{name} {peaks[name].tolist()} over {np.asarray(limit).tolist()} between points"
    # the interpolated motion, densely sampled, lies on the path's segments
    scale = 1e-9 * (1 + np.abs(path).max())
    for polynomial in (hermite_polynomials(t, q, v, a) if len(t) > 1 else []):
        tau = np.linspace(0.0, 1.0, 9)[None, :] * np.diff(t)[:, None]
        samples = sum(polynomial[:, None, :, k] * tau[..., None] ** k for k in range(polynomial.shape[-1]))
        for point in samples.reshape(-1, n):
            d = path[1:] - path[:-1]
            share = np.clip(((point - path[:-1]) * d).sum(1) / np.maximum((d * d).sum(1), 1e-300), 0, 1)
            if np.linalg.norm(path[:-1] + share[:, None] * d - point, axis=1).min() > scale:
                return f"interpolated point {point} is off the path"
    # every corner (a turn of direction) is a published point at rest
    for corner in traj.path[1:-1]:
        at = np.abs(q - corner).max(axis=1).argmin()
        if np.abs(q[at] - corner).max() > scale or v[at].any():
            return f"corner {corner} is not a resting point"
    return None


# ---- a witness search of our own: RRT-Connect on the independent distances -------------------
def _arm_clearance(scene, q):
    from oracles.independent_checker import segment_distances
    q = np.atleast_2d(q)
    p = joint_positions(scene.arm.link_lengths, q)
    d = segment_distances(scene, p[:, :-1].reshape(-1, 2), p[:, 1:].reshape(-1, 2)).reshape(len(q), -1)
    return d.min(axis=1) - scene.arm.link_radius


def _goal_configurations(scenario, rng, count):
    """Configurations whose tip is on the goal: random first n-2 joints, the last two by 2R IK."""
    arm, goal = scenario.scene.arm, np.asarray(scenario.query.goal)
    lengths = np.asarray(arm.link_lengths)
    n = arm.n
    out = []
    for _ in range(count * 20):
        head = rng.uniform(-math.pi, math.pi, n - 2)
        points = joint_positions(lengths[:n - 2], head)[-1] if n > 2 else np.zeros(2)
        base_angle = float(np.sum(head))
        d = goal - points
        r = np.hypot(*d)
        a, b = lengths[-2], lengths[-1]
        c = (r * r - a * a - b * b) / (2 * a * b)
        if abs(c) > 1:
            continue
        for sign in (1, -1):
            q_last = sign * math.acos(c)
            q_prev = math.atan2(d[1], d[0]) - math.atan2(b * math.sin(q_last), a + b * math.cos(q_last)) - base_angle
            q = np.concatenate([head, [(q_prev + math.pi) % (2 * math.pi) - math.pi, q_last]])
            q, inside = _into_box(arm, q)
            if inside:
                out.append(q)
        if len(out) >= count:
            break
    return np.array(out).reshape(-1, n)


def _into_box(arm, q):
    turns = np.ceil((np.where(arm.limited, arm.lower, 0) - q) / (2 * math.pi))
    q = np.where(arm.limited, q + turns * 2 * math.pi, q)
    return q, bool(np.all((q >= arm.lower) & (q <= arm.upper)))


def rrt_witness(scenario, seconds: float = 20.0, seed: int = 0, step: float = 0.1):
    """A joint path from the start to a goal configuration that passes check_trajectory and the
    limit box, or None. Continuous joints move the short way; limited ones never wrap."""
    import time
    rng = np.random.default_rng(seed)
    scene, arm = scenario.scene, scenario.scene.arm
    low = np.where(arm.limited, arm.lower, -math.pi)
    high = np.where(arm.limited, arm.upper, math.pi)

    def delta(a, b):
        d = b - a
        return np.where(arm.limited, d, (d + math.pi) % (2 * math.pi) - math.pi)

    def motion_free(a, b):
        d = delta(a, b)
        count = max(1, int(np.ceil(np.abs(d).max() / 0.01)))
        qs = a + (np.arange(1, count + 1)[:, None] / count) * d
        return bool((_arm_clearance(scene, qs) > 1e-3).all())

    goals = [g for g in _goal_configurations(scenario, rng, 60) if _arm_clearance(scene, g)[0] > 1e-3]
    if not goals:
        return None
    trees = [[np.asarray(scenario.query.start, float)], list(goals)]
    parents = [[-1], [-1] * len(goals)]
    deadline = time.monotonic() + seconds

    def extend(tree, parent, target):
        nodes = np.asarray(tree)
        distances = np.abs(np.stack([delta(nd, target) for nd in nodes])).max(axis=1)
        i = int(distances.argmin())
        d = delta(tree[i], target)
        length = np.abs(d).max()
        new = tree[i] + (d if length <= step else d * (step / length))
        if not motion_free(tree[i], new):
            return None
        tree.append(new)
        parent.append(i)
        return len(tree) - 1

    def branch(tree, parent, i):
        out = []
        while i >= 0:
            out.append(tree[i])
            i = parent[i]
        return out

    side = 0
    while time.monotonic() < deadline:
        target = rng.uniform(low, high)
        a = extend(trees[side], parents[side], target)
        if a is not None:
            other = 1 - side
            while True:   # connect
                b = extend(trees[other], parents[other], trees[side][a])
                if b is None:
                    break
                if np.abs(delta(trees[other][b], trees[side][a])).max() < 1e-9:
                    first = branch(trees[side], parents[side], a)[::-1]
                    second = branch(trees[other], parents[other], b)
                    path = first + second[1:] if side == 0 else second[::-1] + first[::-1][1:]
                    # unwrap continuous joints along the path, densify, check independently
                    q = [path[0]]
                    for point in path[1:]:
                        q.append(q[-1] + delta(q[-1], point))
                    dense = _dense(np.asarray(q), 0.02)
                    if (check_trajectory(scene, scenario.query, dense)
                            and np.all(dense >= arm.lower - 1e-12) and np.all(dense <= arm.upper + 1e-12)):
                        return dense
                    return None
        side = 1 - side
    return None


def stage0_refutation(scenario, certificate, samples: int = 4000, seed: int = 0) -> str | None:
    """Refute a stage-0 certificate from the exact scene data, or None."""
    from oracles.independent_checker import segment_distances
    reason = certificate.reason.value
    query, arm = scenario.query, scenario.scene.arm
    distance = math.hypot(*query.goal)
    if reason == "goal_beyond_reach" and distance - query.goal_tolerance <= arm.total_length:
        return f"goal {distance} within reach {arm.total_length} + tolerance"
    if reason == "goal_inside_inner_reach":
        inner = max(0.0, 2 * max(arm.link_lengths) - arm.total_length)
        if distance + query.goal_tolerance >= inner:
            return "goal disk meets the reachable annulus"
    if reason == "goal_in_obstacle":
        rng = np.random.default_rng(seed)
        angle = rng.uniform(0, 2 * math.pi, samples)
        rho = query.goal_tolerance * np.sqrt(rng.uniform(0, 1, samples))
        rho[: samples // 4] = query.goal_tolerance * (1 - 1e-12)
        points = np.asarray(query.goal) + rho[:, None] * np.stack([np.cos(angle), np.sin(angle)], axis=1)
        clear = segment_distances(scenario.scene, points, points) - arm.link_radius
        if clear.max() > 1e-12:
            return f"a tip position {points[clear.argmax()].tolist()} in the tolerance disk has clearance {clear.max():.3g}"
    return None


# ---- the sweep driver the run*.py scripts share ----------------------------------------------
def sweep_arguments(argv=None, budget: bool = True, coarse: bool = False):
    import argparse

    parser = argparse.ArgumentParser()
    parser.add_argument("--count", type=int, default=20)
    parser.add_argument("--first", type=int, default=0)
    if budget:
        parser.add_argument("--budget", type=float, default=1.0)
    parser.add_argument("--only", default="")
    if coarse:
        parser.add_argument("--coarse", action="store_true")
    return parser.parse_args(argv)


def record_wrong(out: Path, name: str, wrong: str, counts, scenario: Scenario, witness=None) -> None:
    """Count, print and save a wrong answer (its scene as YAML, the witness motion beside it)."""
    counts["WRONG"] += 1
    print(f"WRONG {name}: {wrong}", flush=True)
    (out / f"{name}.yaml").write_text(scenario_yaml(scenario, wrong))
    if witness is not None:
        np.save(out / f"{scenario.name}_witness.npy", witness)


def sweep(classes: dict, args, case, catch_crashes: bool = True) -> dict:
    """Per class, ``args.count`` cases from consecutive seeds (a generator may return None to
    skip a seed); ``case(made, counts, out, next_seed)`` referees one. Prints and returns the
    counts; with ``catch_crashes`` a case that raises is counted and its scene saved."""
    import collections
    import time
    import traceback

    out = Path(__file__).resolve().parent / "found"
    out.mkdir(exist_ok=True)
    summary = {}
    for name, make in classes.items():
        if args.only and args.only not in name:
            continue
        counts = collections.Counter()
        began = time.perf_counter()
        seed = args.first
        while counts["cases"] < args.count:
            made = make(seed)
            seed += 1
            if made is None:
                continue
            counts["cases"] += 1
            if not catch_crashes:
                case(made, counts, out, seed)
                continue
            try:
                case(made, counts, out, seed)
            except Exception:
                scenario = made[0] if isinstance(made, tuple) else made
                counts["crash"] += 1
                print(f"CRASH {scenario.name}\n{traceback.format_exc()}", flush=True)
                (out / f"crash_{scenario.name}.yaml").write_text(scenario_yaml(scenario))
        counts["seconds"] = round(time.perf_counter() - began, 1)
        summary[name] = dict(counts)
        print(name, dict(counts), flush=True)
    return summary


def report_part(part: str, wrong: list[str], counts, began: float) -> None:
    """An adversary script's lines for one finished part: each wrong answer, then its counts."""
    for w in wrong:
        print(f"WRONG [{part}] {w}", flush=True)
    counts["wrong"] += len(wrong)
    counts["seconds"] = round(time.perf_counter() - began, 1)
    print(part, dict(sorted(counts.items())), flush=True)

