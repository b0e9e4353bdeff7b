"""Generated hard scenes, kept for the tests and the benchmarks: caged last links and thick-link
pockets. Seeded: the same (kind, n, seed) always gives the same scene. Labels come from the
adaptive whole-box oracle (``torus_octree``) or, for a pocket built around its witness motion,
from the independent checker accepting that motion; neither shares code with the planner.

- ``caged_last_link(n, seed)``: links 1..n-1 hemmed in by posts near their ends, the last link
  between two posts beside its pivot, the goal behind the last link's pivot within its reach
  (so every stage's set before the last comes within the remaining reach of the goal, and only
  the last lift can prove it out of reach).
- ``thick_link_pocket(n, seed, clearance)``: a thick arm (link radius 3-6 cm) whose goal lies at
  the bottom of a pocket cut into a wall, the pocket ``clearance`` wider than the link's
  diameter on each side together (negative: narrower, so the link cannot enter); the start
  outside the wall, the straight joint motion to the goal configuration the pocket was cut
  around kept as the witness when it clears.
"""
from __future__ import annotations

import math

import numpy as np

from fibration_ros.core.scenario_file import Scenario
from fibration_ros.core.scene import Arm, Circle, PolygonObstacle, Query, Scene


def _direction(angle: float) -> np.ndarray:
    return np.array([math.cos(angle), math.sin(angle)])


def _joints(lengths, q) -> tuple[np.ndarray, np.ndarray]:
    phi = np.cumsum(q)
    steps = np.asarray(lengths)[:, None] * np.stack([np.cos(phi), np.sin(phi)], axis=1)
    return np.vstack([np.zeros(2), np.cumsum(steps, axis=0)]), phi


def _segment_distance(p, a, b) -> float:
    ab = b - a
    t = min(1.0, max(0.0, float((p - a) @ ab / (ab @ ab))))
    return float(np.linalg.norm(p - a - t * ab))


def _clearance(lengths, q, circles) -> float:
    points, _ = _joints(lengths, q)
    return min((_segment_distance(c, points[k], points[k + 1]) - r for c, r in circles
                for k in range(len(lengths))), default=math.inf)


def _posts_beside(pivot, angle, rng, distance, gap, radius) -> list:
    """Two posts either side of the ray from ``pivot`` at ``angle``, ``distance`` along it, each
    ``gap`` (drawn) from the ray."""
    posts = []
    for side in (1.0, -1.0):
        r = rng.uniform(*radius)
        offset = r + rng.uniform(*gap)
        posts.append((pivot + distance * _direction(angle) + side * offset * _direction(angle + math.pi / 2), r))
    return posts


def caged_last_link(n: int, seed: int) -> Scenario | None:
    """A caged-last-link scene (module docstring), or None when the draw gives no valid query
    (the start too close to a post, the goal inside one or out of reach)."""
    rng = np.random.default_rng(seed)
    lengths = rng.uniform(0.7, 1.0, n) * (3 / n)   # every arm about 2.5 m long
    start = rng.uniform(-math.pi, math.pi, n)
    points, phi = _joints(lengths, start)
    posts = []
    for k in range(n - 1):
        posts += _posts_beside(points[k], phi[k], rng, 0.8 * lengths[k], (0.02, 0.05), (0.08, 0.14))
    posts += _posts_beside(points[-2], phi[-1], rng, rng.uniform(0.25, 0.4) * lengths[-1], (0.02, 0.05),
                           (0.1, 0.16))
    goal = points[-2] + lengths[-1] * rng.uniform(0.6, 0.95) * _direction(phi[-1] + math.pi + rng.uniform(-0.6, 0.6))
    tolerance = 0.02
    posts = [(c, r) for c, r in posts if np.linalg.norm(c) > r + 0.05]   # the base stays free
    if (_clearance(lengths, start, posts) < 0.01 or any(np.linalg.norm(goal - c) <= r + tolerance for c, r in posts)
            or np.linalg.norm(goal) > lengths.sum() - tolerance):
        return None
    circles = tuple(Circle(tuple(map(float, c)), float(r)) for c, r in posts)
    return Scenario(f"caged_last_link_{n}r_{seed}", Scene(Arm(tuple(map(float, lengths))), circles),
                    Query(tuple(map(float, start)), tuple(map(float, goal)), tolerance))


def first_valid(make, count: int, first_seed: int = 0) -> list:
    """The first ``count`` draws ``make(seed)`` gives that are not None, seeds first_seed, ..."""
    found, seed = [], first_seed
    while len(found) < count:
        made = make(seed)
        if made is not None:
            found.append(made)
        seed += 1
    return found


def caged_last_links(n: int, count: int, first_seed: int = 0) -> list[Scenario]:
    """The first ``count`` valid caged-last-link scenes of n links from seeds first_seed, ..."""
    return first_valid(lambda seed: caged_last_link(n, seed), count, first_seed)


def _pocket_wall(tip, direction, half_width: float, depth: float, bottom_gap: float, rng) -> PolygonObstacle:
    """A U-shaped wall around a pocket along ``direction``: the pocket's mouth ``depth`` before
    the tip, its bottom ``bottom_gap`` beyond it, ``half_width`` from its axis on each side."""
    normal = np.array([-direction[1], direction[0]])
    mouth, bottom = tip - depth * direction, tip + bottom_gap * direction
    side, thickness = rng.uniform(0.1, 0.25), rng.uniform(0.1, 0.2)
    corners = [mouth + (half_width + side) * normal, mouth + half_width * normal, bottom + half_width * normal,
               bottom - half_width * normal, mouth - half_width * normal, mouth - (half_width + side) * normal,
               bottom + thickness * direction - (half_width + side) * normal,
               bottom + thickness * direction + (half_width + side) * normal]
    return PolygonObstacle(tuple(tuple(map(float, c)) for c in corners))


def _retraction(lengths, goal_q: np.ndarray, distance: float, steps: int = 200) -> np.ndarray | None:
    """Configurations backing the last link out of its pocket along its own axis: the tip moves
    ``distance`` back along the last link, whose angle stays; links 1..n-1 follow the pivot by
    damped Newton continuation. None when they cannot keep up (the pivot out of their reach)."""
    n = len(lengths)
    lengths = np.asarray(lengths, dtype=float)
    q = np.array(goal_q, dtype=float)
    angle = float(q.sum())
    axis = _direction(angle)
    pivot0 = _joints(lengths, q)[0][-2]
    path = [q.copy()]
    for s in np.linspace(0.0, distance, steps + 1)[1:]:
        target = pivot0 - s * axis
        for _ in range(20):
            points, phi = _joints(lengths[:-1], q[:-1])
            error = target - points[-1]
            if np.linalg.norm(error) < 1e-10:
                break
            jacobian = np.array([[-(lengths[j:n - 1] * np.sin(phi[j:])).sum() for j in range(n - 1)],
                                 [(lengths[j:n - 1] * np.cos(phi[j:])).sum() for j in range(n - 1)]])
            q[:-1] += jacobian.T @ np.linalg.solve(jacobian @ jacobian.T + 1e-8 * np.eye(2), error)
        if np.linalg.norm(error) > 1e-8:
            return None
        q[-1] = angle - q[:-1].sum()
        path.append(q.copy())
    return np.array(path)


def thick_link_pocket(n: int, seed: int, clearance: float) -> tuple[Scenario, np.ndarray | None] | None:
    """A thick-link pocket scene (module docstring) and its witness, the motion from the start
    (the arm backed out of the pocket) into it, or None for the witness when the pocket is
    narrower than the link (``clearance`` < 0); None when the draw gives no valid query (n >= 3:
    a 2R arm cannot move its last link along its own axis)."""
    from oracles.independent_checker import check_trajectory
    rng = np.random.default_rng(seed)
    lengths = rng.uniform(0.7, 1.0, n) * (2.4 / n)
    radius = float(rng.uniform(0.03, 0.06))
    goal_q = rng.uniform(-math.pi, math.pi, n)
    points, phi = _joints(lengths, goal_q)
    depth = float(rng.uniform(0.25, 0.5)) * lengths[-1]
    wall = _pocket_wall(points[-1], _direction(phi[-1]), radius + 0.5 * max(clearance, 0.0) + min(clearance, 0.0),
                        depth, radius + 0.01, rng)
    scene = Scene(Arm(tuple(map(float, lengths)), link_radius=radius), (wall,))
    path = _retraction(lengths, goal_q, depth + radius + 0.05)
    if path is None or _polygon_clearance(scene, path[-1]) < 0.01:
        return None
    query = Query(tuple(map(float, path[-1])), tuple(map(float, points[-1])), 0.02)
    scenario = Scenario(f"thick_link_pocket_{n}r_{seed}_{clearance:g}", scene, query)
    if clearance <= 0:
        return scenario, None
    witness = path[::-1]
    if not check_trajectory(scene, query, witness).ok:
        return None
    return scenario, witness


def thick_link_pockets(n: int, count: int, clearance: float, first_seed: int = 0) -> list:
    """The first ``count`` valid (scenario, witness) pocket draws of n links."""
    return first_valid(lambda seed: thick_link_pocket(n, seed, clearance), count, first_seed)


def _polygon_clearance(scene: Scene, q) -> float:
    """The thick arm's clearance from the scene's polygons at q (shapely, exact distances)."""
    import shapely
    points, _ = _joints(scene.arm.link_lengths, q)
    links = shapely.LineString(points)
    return min(float(shapely.Polygon(o.shell).distance(links)) for o in scene.obstacles) - scene.arm.link_radius
