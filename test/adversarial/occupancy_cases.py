"""Generated occupancy-grid cases and an exact referee of the two-sided answers.

Nothing here uses the planner's grid geometry (no merging, no OUTER/INNER, no sweep): the referee
works on the cell squares the message defines (``oracles.occupancy_maps.cell_squares``) and the
plane outside the grid as its own polygon, with
- ``check_trajectory`` (dense exact sampling plus conservative advancement) for every
  trajectory: a two-sided ``feasible`` against every occupied and unknown square and the plane
  beyond the grid (and the scene's other obstacles), a ``depends_on_unknown_space`` motion
  against the occupied squares;
- the cells a ``depends_on_unknown_space`` motion meets, found by sampling it (a point of link k
  moves at most D_k between samples, so a cell within the link radius of a sampled link is met):
  each must be among the cells the answer names, and a sampled link outside the grid must set
  ``leaves_grid``;
- witnesses: the generator builds the grid around a motion, filling only cells its links keep
  clear of by more than half their displacement between samples (checked again by
  ``check_trajectory``), so the problem is feasible with the unknown cells free (a ``free``
  witness) or with them occupied too (a ``clear`` witness): an ``infeasible`` answer, or an
  obstacle-model proof beside a clear witness, is wrong;
- the torus oracle over the squares (``oracles.occupancy_oracle.decide_cells``) for 2R and 3R:
  the grid is padded with free cells (the free model: the plane beyond is free) or blocked cells
  (the obstacle model) so that it covers the reach.

Families (``FAMILIES``): witnesses among speckle with random frames (yaw 0, 0.3, pi/2, pi or any,
origins that put cell edges through the base, grids whose edge crosses the reach), slots exactly
one cell wide around a static link, hair-thin gaps, thick links beside single cells, unknown
cells that are the only gap, starts and goals in unknown cells, one-cell, all-free and
all-unknown maps, and thresholds at their boundaries.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np
import shapely

from fibration_ros.core.scene import Arm, Query, Scene, PolygonObstacle
from oracles.independent_checker import check_trajectory, joint_positions
from oracles.occupancy_maps import cell_squares

UNKNOWN, FREE, OCCUPIED = -1, 0, 100


@dataclass
class GridCase:
    """One generated problem: an arm, a query, a grid (values (height, width), row 0 at
    ``origin`` = (x, y, yaw)) with its thresholds, other obstacles, and perhaps a witness motion
    (``witness_kind``: ``free`` avoids the occupied cells, ``clear`` every occupied and unknown
    cell and the plane beyond the grid)."""

    family: str
    seed: int
    arm: Arm
    query: Query
    data: np.ndarray
    resolution: float
    origin: tuple
    occupied_threshold: int = 65
    free_threshold: int = 25
    obstacles: tuple = ()
    witness: np.ndarray | None = None
    witness_kind: str | None = None
    note: str = ""
    extra: dict = field(default_factory=dict)

    def classes(self):
        """(occupied, unknown) masks by the thresholds, computed here (not the planner's)."""
        data = np.asarray(self.data, dtype=int)
        occupied = data >= self.occupied_threshold
        unknown = ~occupied & ((data < 0) | (data > self.free_threshold))
        return occupied, unknown

    @property
    def reach(self) -> float:
        return float(sum(self.arm.link_lengths)) + self.arm.link_radius


# ---- the referee's geometry ----------------------------------------------------------------
def grid_rectangle(shape, resolution, origin) -> shapely.Polygon:
    height, width = shape
    x, y, yaw = origin
    corners = np.array([[0, 0], [width, 0], [width, height], [0, height]], dtype=float) * resolution
    return shapely.Polygon(np.stack([x + math.cos(yaw) * corners[:, 0] - math.sin(yaw) * corners[:, 1],
                                     y + math.sin(yaw) * corners[:, 0] + math.cos(yaw) * corners[:, 1]], axis=1))


def to_grid_frame(points, resolution, origin) -> np.ndarray:
    x, y, yaw = origin
    p = np.asarray(points, dtype=float) - (x, y)
    return np.stack([math.cos(yaw) * p[..., 0] + math.sin(yaw) * p[..., 1],
                     -math.sin(yaw) * p[..., 0] + math.cos(yaw) * p[..., 1]], axis=-1) / resolution


def near_cells(shape, resolution, origin, distance) -> np.ndarray:
    """Cells whose square comes within ``distance`` of the base (the others no link meets)."""
    height, width = shape
    base = to_grid_frame(np.zeros(2), resolution, origin)
    columns, rows = np.arange(width), np.arange(height)
    dx = np.maximum(np.maximum(columns - base[0], base[0] - columns - 1), 0)
    dy = np.maximum(np.maximum(rows - base[1], base[1] - rows - 1), 0)
    return np.hypot(dy[:, None], dx[None, :]) * resolution <= distance


def _polygons(geometry, name) -> tuple:
    return tuple(PolygonObstacle(tuple(p.exterior.coords[:-1]), tuple(tuple(h.coords[:-1]) for h in p.interiors),
                                 f"{name} {i}") for i, p in enumerate(shapely.get_parts(geometry)) if not p.is_empty)


def referee_obstacles(case: GridCase, mask, beyond: bool) -> tuple:
    """The True cells' squares (near the reach) and, with ``beyond``, the plane outside the grid
    within a box about the reach, as polygons; and the case's other obstacles."""
    shape = case.data.shape
    near = mask & near_cells(shape, case.resolution, case.origin, case.reach + 1e-3)
    union = shapely.union_all(cell_squares(near, case.resolution, case.origin))
    parts = _polygons(union, "cells")
    if beyond:
        side = case.reach + 1.0
        outside = shapely.box(-side, -side, side, side).difference(grid_rectangle(shape, case.resolution, case.origin))
        parts += _polygons(outside, "beyond the grid")
    return tuple(case.obstacles) + parts


def referee_scene(case: GridCase, model: str) -> Scene:
    """``obstacle``: every occupied and unknown cell and the plane beyond; ``free``: the
    occupied cells alone."""
    occupied, unknown = case.classes()
    if model == "obstacle":
        return Scene(case.arm, referee_obstacles(case, occupied | unknown, beyond=True))
    return Scene(case.arm, referee_obstacles(case, occupied, beyond=False))


def link_motion_bounds(lengths, steps) -> np.ndarray:
    """(S, n): how far a point of link k moves at most along each joint step (S, n)."""
    lengths = np.asarray(lengths, dtype=float)
    n = len(lengths)
    lever = np.triu(np.cumsum(np.triu(np.tile(lengths, (n, 1))), axis=1))   # joint i to the end of link k
    return np.abs(steps) @ lever


def sample_motion(lengths, positions, step: float):
    """Configurations along the straight motions through ``positions``, no point moving more
    than ``step`` between neighbours, and per configuration and link the largest move to a
    neighbour (half of it bounds how far the link strays from the samples)."""
    positions = np.atleast_2d(np.asarray(positions, dtype=float))
    if len(positions) == 1:
        return positions, np.zeros(positions.shape)
    moves = np.diff(positions, axis=0)
    counts = np.maximum(1, np.ceil(link_motion_bounds(lengths, moves).max(axis=1) / step)).astype(int)
    pieces = [positions[i] + np.linspace(0, 1, c, endpoint=False)[:, None] * moves[i] for i, c in enumerate(counts)]
    samples = np.concatenate(pieces + [positions[-1:]])
    piece = link_motion_bounds(lengths, np.diff(samples, axis=0))
    around = np.zeros(samples.shape)
    around[:-1] = piece
    around[1:] = np.maximum(around[1:], piece)
    return samples, around


def met_cells(case: GridCase, positions, mask, step: float = 2e-3, slack: bool = False, extra: float = 0.0):
    """Cells of ``mask`` a sampled link meets (within the link radius; ``slack``: within the
    radius plus half the link's move to a neighbour sample plus ``extra``, every cell the motion
    may come within ``extra`` of), and whether a sampled thick link leaves the grid rectangle."""
    samples, around = sample_motion(case.arm.link_lengths, positions, step)
    joints = joint_positions(case.arm.link_lengths, samples)
    a, b = joints[:, :-1].reshape(-1, 2), joints[:, 1:].reshape(-1, 2)
    radius = case.arm.link_radius + (around.reshape(-1) / 2 + extra if slack else 0.0)
    segments = shapely.linestrings(np.stack([a, b], axis=1))
    rows, columns = np.nonzero(mask)
    met = np.zeros(mask.shape, dtype=bool)
    if len(rows):
        squares = cell_squares(mask, case.resolution, case.origin)
        tree = shapely.STRtree(squares)
        radii = np.broadcast_to(radius, (len(segments),))
        # an exact test on the samples: STRtree's dwithin is GEOS's distance <= radius
        hit = tree.query(segments, predicate="dwithin", distance=radii)[1] if radii.max() > 0 else \
            tree.query(segments, predicate="intersects")[1]
        met[rows[hit], columns[hit]] = True
    rectangle = grid_rectangle(case.data.shape, case.resolution, case.origin)
    # the plane beyond the (closed) grid is open: a thick link meets it when it lies nearer its
    # boundary than the radius, or crosses it
    near_edge = shapely.distance(segments, rectangle.exterior) < radius
    leaves = bool((~shapely.within(segments, rectangle) | near_edge).any())
    return met, leaves


# ---- the referee --------------------------------------------------------------------------
def _limits_hold(arm: Arm, positions) -> str | None:
    q = np.asarray(positions, dtype=float)
    lower, upper = np.asarray(arm.lower), np.asarray(arm.upper)
    if np.any(q < lower - 1e-12) or np.any(q > upper + 1e-12):
        return "outside the joint limits"
    return None


def judge(case: GridCase, result, model: str = "two_sided", oracle: dict | None = None) -> list[str]:
    """What is wrong with ``result`` (a PlanResult of ``model``) for ``case``: [] when nothing."""
    wrong = []
    status = result.status.value
    space = result.stats.get("unknown_space", {})
    if space.get("model") != model and status != "unknown":
        wrong.append(f"answer says model {space.get('model')}, asked {model}")
    holds_for = space.get("holds_for")
    if status == "feasible":
        positions = result.trajectory.positions
        need = "obstacle" if (model != "free" or holds_for == "any") else "free"
        report = check_trajectory(referee_scene(case, need), case.query, positions)
        if not report.ok:
            wrong.append(f"feasible (holds_for {holds_for}) fails the referee against the {need} model: "
                         f"{report.detail}")
        limits = _limits_hold(case.arm, positions)
        if limits:
            wrong.append(f"feasible {limits}")
        if model == "two_sided" and holds_for != "any":
            wrong.append(f"two-sided feasible holds only for {holds_for}")
        if model == "free" and holds_for == "free":
            wrong += _crossed_misses(case, positions, space.get("crossed"))
    elif status == "infeasible":
        proof_model = "free" if (holds_for == "any" or model == "free") else "obstacle"
        if model == "two_sided" and holds_for != "any":
            wrong.append(f"two-sided infeasible holds only for {holds_for}")
        if case.witness is not None and (case.witness_kind == "clear" or proof_model == "free"):
            wrong.append(f"infeasible (proof for the {proof_model} model, {result.certificate.reason.value}) "
                         f"beside a {case.witness_kind} witness")
        if oracle and oracle.get(proof_model) == "feasible":
            wrong.append(f"infeasible ({result.certificate.reason.value}) where the torus oracle finds a motion "
                         f"with the {proof_model} model")
    elif result.unknown_reason is not None and result.unknown_reason.value == "depends_on_unknown_space":
        motion = np.asarray(space["motion"]["positions"])
        report = check_trajectory(referee_scene(case, "free"), case.query, motion)
        if not report.ok:
            wrong.append(f"depends_on_unknown_space motion fails against the occupied cells: {report.detail}")
        wrong += _crossed_misses(case, motion, space.get("crossed"))
        sides = {side["unknown_cells"]: side for side in space.get("sides", [])}
        if sides.get("obstacle", {}).get("status") == "infeasible":
            if case.witness is not None and case.witness_kind == "clear":
                wrong.append("the obstacle model proved infeasible beside a clear witness")
            if oracle and oracle.get("obstacle") == "feasible":
                wrong.append("the obstacle model proved infeasible where the torus oracle finds a motion")
    if model == "two_sided" and status == "feasible" and oracle and oracle.get("obstacle") == "infeasible":
        wrong.append("feasible where the torus oracle proves none with the unknown cells occupied")
    return wrong


def _crossed_misses(case: GridCase, motion, crossed) -> list[str]:
    """The unknown cells the motion meets that ``crossed`` does not name, and a missed exit."""
    if crossed is None:
        return ["a motion through unknown space names no crossed cells"]
    occupied, unknown = case.classes()
    met, leaves = met_cells(case, motion, unknown)
    named = np.zeros(unknown.shape, dtype=bool)
    for c0, r0, c1, r1 in crossed["rectangles"]:
        named[r0:r1, c0:c1] = True
    wrong = []
    missed = met & ~named
    if missed.any():
        rows, columns = np.nonzero(missed)
        wrong.append(f"crossed misses {int(missed.sum())} unknown cells the motion meets, e.g. (row, column) "
                     f"{list(zip(rows[:3].tolist(), columns[:3].tolist()))}")
    if (named & ~unknown).any():
        wrong.append(f"crossed names {int((named & ~unknown).sum())} cells that are not unknown")
    if crossed["cells"] != int(named.sum()):
        wrong.append(f"crossed counts {crossed['cells']} cells but its rectangles hold {int(named.sum())}")
    if leaves and not crossed["leaves_grid"]:
        wrong.append("the motion leaves the grid but leaves_grid is false")
    return wrong


# ---- the torus oracle over the squares -------------------------------------------------------
def padded(case: GridCase, mask, fill: bool, cells_per_joint: int):
    """``mask`` grown by enough cells of value ``fill`` on every side that it covers the reach
    (the oracle's plane beyond its grid is free), and the origin of the larger grid."""
    lengths = np.asarray(case.arm.link_lengths)
    bound = math.pi / cells_per_joint * sum(lengths[i:].sum() for i in range(len(lengths)))
    need = case.reach + bound + 1e-3
    height, width = mask.shape
    base = to_grid_frame(np.zeros(2), case.resolution, case.origin)
    radius = need / case.resolution
    pad = int(math.ceil(max(radius - base[0], radius - base[1], base[0] + radius - width,
                            base[1] + radius - height, 0))) + 1
    grown = np.pad(mask, pad, constant_values=fill)
    x, y, yaw = case.origin
    shift = -pad * case.resolution
    origin = (x + math.cos(yaw) * shift - math.sin(yaw) * shift, y + math.sin(yaw) * shift + math.cos(yaw) * shift, yaw)
    return grown, origin


def torus_labels(case: GridCase, cells_per_joint: int = 96) -> dict:
    """The oracle's verdict ("feasible", "infeasible" or None) per one-sided model."""
    from oracles.occupancy_oracle import decide_cells

    if case.obstacles or case.query.kind != "point" or any(limit is not None for limit in case.arm.joint_limits):
        return {}
    occupied, unknown = case.classes()
    near = near_cells(case.data.shape, case.resolution, case.origin, case.reach + 0.5)
    labels = {}
    for model, mask, fill in (("free", occupied & near, False), ("obstacle", (occupied | unknown), True)):
        grown, origin = padded(case, mask, fill, cells_per_joint)
        labels[model] = decide_cells(case.arm, case.query, grown, case.resolution, origin, cells_per_joint)
    return labels


# ---- generators ----------------------------------------------------------------------------
YAWS = (0.0, 0.3, math.pi / 2, math.pi, -math.pi / 2)


def _yaw(rng) -> float:
    return float(YAWS[rng.integers(len(YAWS))]) if rng.random() < 0.7 else float(rng.uniform(-math.pi, math.pi))


def frame(rng, reach: float, resolution: float, yaw: float, cover: bool = True):
    """(shape, origin): a grid about the base. The base sits on a cell edge or corner (a third of
    the draws), a cell centre, or anywhere; ``cover``: the grid holds the reach (else an edge of
    it crosses the reach somewhere between a fifth of it and all of it)."""
    half = int(math.ceil(reach / resolution)) + 2
    kind = rng.integers(3)
    offset = np.zeros(2) if kind == 0 else (np.full(2, 0.5) if kind == 1 else rng.uniform(0, 1, 2))
    low, high = np.array([half, half]), np.array([half, half])
    if not cover:
        side = rng.integers(4)
        cut = int(math.floor(rng.uniform(0.2, 1.0) * reach / resolution))
        (low if side < 2 else high)[side % 2] = cut
    base = low + offset   # the base's cell coordinates
    width, height = int(low[0] + high[0] + 1), int(low[1] + high[1] + 1)
    u, v = base * resolution
    origin = (-(math.cos(yaw) * u - math.sin(yaw) * v), -(math.sin(yaw) * u + math.cos(yaw) * v), yaw)
    return (height, width), origin


def random_motion(rng, arm: Arm, moves: int, size: float = 1.2) -> np.ndarray:
    start = rng.uniform(-math.pi, math.pi, arm.n)
    steps = rng.uniform(-size, size, (moves, arm.n))
    return np.vstack([start, start + np.cumsum(steps, axis=0)])


def _tip(arm: Arm, q) -> np.ndarray:
    return joint_positions(arm.link_lengths, q)[-1]


def _fill(rng, free_cells, p_occupied: float, p_unknown: float, blobs: int = 0, centres=None):
    """Values of the cells: iid speckle outside ``free_cells`` (kept free), and perhaps blobs."""
    draw = rng.random(free_cells.shape)
    data = np.where(draw < p_occupied, OCCUPIED, np.where(draw < p_occupied + p_unknown, UNKNOWN, FREE))
    if blobs and centres is not None:
        for _ in range(blobs):
            centre = centres[rng.integers(len(centres))]
            radius = rng.uniform(1.0, 4.0)
            rows, columns = np.indices(free_cells.shape)
            inside = np.hypot(rows + 0.5 - centre[0], columns + 0.5 - centre[1]) <= radius
            data[inside] = OCCUPIED if rng.random() < 0.6 else UNKNOWN
    data[free_cells] = FREE
    return data.astype(np.int8)


def witness_case(seed: int, family: str = "speckle", n: int | None = None) -> GridCase | None:
    """A grid built around a random motion (the witness): cells its links come within ``gap`` of
    (plus half their move between samples) stay free, the rest are speckle and blobs; the
    variants put unknown cells on the motion (``through``), at the start (``start_unknown``) or
    the goal (``goal_unknown``), or let the grid's edge cross the reach (``edge``). None when the
    draw leaves no clear witness."""
    rng = np.random.default_rng(seed)
    n = n or (int(rng.integers(4, 7)) if family == "long" else int(rng.choice([2, 3])))
    lengths = tuple(float(v) for v in rng.uniform(0.3, 1.0, n))
    resolution = float(rng.choice([0.02, 0.05, 0.1, 0.13, 0.2]))
    radius = float(rng.choice([0.0, 0.01, 0.02, 0.45 * resolution, rng.uniform(0.03, 0.15)]))
    if family == "thick":
        radius, resolution = float(rng.uniform(0.06, 0.2)), float(rng.choice([0.02, 0.05]))
    arm = Arm(lengths, link_radius=radius)
    moves = int(rng.integers(3, 6)) if family == "maze" else int(rng.integers(1, 4))
    motion = random_motion(rng, arm, moves, size=float(rng.uniform(0.3, 1.5)))
    reach = sum(lengths) + radius
    shape, origin = frame(rng, reach, resolution, _yaw(rng), cover=family != "edge")
    goal = _tip(arm, motion[-1])
    query = Query(tuple(motion[0]), (float(goal[0]), float(goal[1])), float(rng.choice([0.01, 0.02, 0.05])))
    case = GridCase(family, seed, arm, query, np.zeros(shape, dtype=np.int8), resolution, origin)
    gap = float(rng.choice([1e-3, 1e-4, 0.01, 0.05] if family != "maze" else [1e-4, 1e-3, 5e-3]))
    near, leaves = met_cells(case, motion, np.ones(shape, dtype=bool), step=min(5e-3, resolution / 4), slack=True,
                             extra=gap)
    p_occupied = float(rng.choice([0.02, 0.1, 0.3, 0.7, 1.0] if family != "thick" else [0.002, 0.01, 0.03]))
    p_unknown = float(rng.uniform(0, 1 - p_occupied)) * (0 if family == "thick" else 1)
    if family == "maze":   # everything the motion keeps clear of is blocked
        p_occupied = float(rng.choice([1.0, 0.8, 0.5]))
        p_unknown = 1.0 - p_occupied
    centres = np.argwhere(~near)
    case.data = _fill(rng, near, p_occupied, p_unknown, int(rng.integers(0, 4)), centres)
    kind = "free" if leaves else "clear"
    if family == "through":
        met, _ = met_cells(case, motion[len(motion) // 2:len(motion) // 2 + 2] if len(motion) > 2 else motion,
                           np.ones(shape, dtype=bool))
        chosen = met & (rng.random(shape) < 0.5)
        case.data[chosen] = UNKNOWN
        kind = "free" if chosen.any() else kind
    elif family == "start_unknown":
        met, _ = met_cells(case, motion[:1], np.ones(shape, dtype=bool))
        case.data[met] = UNKNOWN
        kind = "free"
    elif family == "goal_unknown":
        cell = np.floor(to_grid_frame(goal, resolution, origin)).astype(int)
        if 0 <= cell[1] < shape[0] and 0 <= cell[0] < shape[1]:
            case.data[cell[1], cell[0]] = UNKNOWN
            kind = "free"
    case.witness, case.witness_kind = motion, kind
    if family == "beside":
        case = _beside(case, rng)
    if not check_trajectory(referee_scene(case, "obstacle" if kind == "clear" else "free"), case.query, motion).ok:
        return None   # the witness must hold (it always should: its cells were kept clear)
    return case


def _beside(case: GridCase, rng) -> GridCase:
    """Other obstacles beside the grid (circles and triangles the witness keeps clear of), joint
    limits about the witness (the start on a limit a third of the time) and a pose or joint goal."""
    from fibration_ros.core.scene import circle_obstacle, polygon_obstacle

    motion = case.witness
    kind = "obstacle" if case.witness_kind == "clear" else "free"
    for index in range(int(rng.integers(1, 5))):
        centre = rng.uniform(-1, 1, 2) * case.reach
        size = float(rng.uniform(0.02, 0.2))
        if rng.random() < 0.5:
            obstacle = circle_obstacle(centre.tolist(), size, f"circle {index}")
        else:
            corners = centre + size * rng.uniform(-1, 1, (3, 2))
            if abs(np.cross(corners[1] - corners[0], corners[2] - corners[0])) < 1e-4:
                continue
            obstacle = polygon_obstacle(corners.tolist(), (), f"triangle {index}")
        trial = replace(case, obstacles=case.obstacles + (obstacle,))
        if check_trajectory(referee_scene(trial, kind), case.query, motion).ok:
            case = trial
    margin = float(rng.choice([0.0, 0.05, 0.5]))
    if rng.random() < 0.6:
        limits = tuple((float(lo - margin), float(hi + margin)) if rng.random() < 0.7 else None
                       for lo, hi in zip(motion.min(axis=0), motion.max(axis=0)))
        case = replace(case, arm=Arm(case.arm.link_lengths, link_radius=case.arm.link_radius, joint_limits=limits))
    goal = rng.random()
    if goal < 0.35:
        theta = float(np.sum(motion[-1]))
        query = Query.pose(tuple(motion[0]), case.query.goal[0], case.query.goal[1], theta, case.query.goal_tolerance, 0.05)
        case = replace(case, query=query)
    elif goal < 0.7:
        case = replace(case, query=Query.joints(tuple(motion[0]), tuple(motion[-1]), 0.02))
    return case


HAIR_GAPS = (1e-6, 1e-8, 3e-9, 1.5e-9, 1e-9, 5e-10, 1e-12, 0.0, -1e-10)


def hair_case(seed: int) -> GridCase | None:
    """A witness case whose link radius is then set so that the start lies ``eps`` (HAIR_GAPS,
    from 1e-6 m down to touching and just inside) from the nearest occupied or unknown cell (or
    the plane beyond the grid): the search's margin shrinks to fit the start, so its motions
    graze the cells. The witness stays only where it still holds."""
    case = witness_case(seed, "speckle")
    if case is None:
        return None
    rng = np.random.default_rng(seed + 104729)
    eps = float(HAIR_GAPS[rng.integers(len(HAIR_GAPS))])
    occupied, unknown = case.classes()
    blocked = referee_obstacles(case, occupied | unknown, beyond=True)
    joints = joint_positions(case.arm.link_lengths, np.asarray(case.query.start))
    links = shapely.linestrings(np.stack([joints[:-1], joints[1:]], axis=1))
    geometry = shapely.union_all([o.geometry() for o in blocked])
    distance = float(shapely.distance(links, geometry).min())
    if not 0 < distance - eps < 0.5:
        return None
    arm = Arm(case.arm.link_lengths, link_radius=distance - eps)
    hair = replace(case, arm=arm, family="hair", note=f"the start {eps:g} m from the nearest blocked cell",
                   witness=None, witness_kind=None)
    hair.extra["eps"] = eps
    for kind, model in (("clear", "obstacle"), ("free", "free")):
        if eps > 0 and check_trajectory(referee_scene(hair, model), hair.query, case.witness).ok:
            hair.witness, hair.witness_kind = case.witness, kind
            break
    return hair


def random_case(seed: int) -> GridCase:
    """No witness: speckle and blobs about a 2R arm, a random start clear of them and a random
    goal (the torus oracle judges proofs and motions)."""
    rng = np.random.default_rng(seed)
    lengths = tuple(float(v) for v in rng.uniform(0.3, 1.0, 2))
    resolution = float(rng.choice([0.05, 0.1, 0.2]))
    arm = Arm(lengths, link_radius=float(rng.choice([0.0, 0.02, 0.05])))
    start = rng.uniform(-math.pi, math.pi, 2)
    shape, origin = frame(rng, sum(lengths) + arm.link_radius, resolution, _yaw(rng), cover=rng.random() < 0.8)
    goal = _tip(arm, rng.uniform(-math.pi, math.pi, 2))
    query = Query(tuple(start), (float(goal[0]), float(goal[1])), 0.03)
    case = GridCase("random", seed, arm, query, np.zeros(shape, dtype=np.int8), resolution, origin)
    near, _ = met_cells(case, start[None], np.ones(shape, dtype=bool), step=0.01, slack=True, extra=0.01)
    p_occupied = float(rng.choice([0.05, 0.15, 0.3]))
    case.data = _fill(rng, near, p_occupied, float(rng.uniform(0, 0.3)), int(rng.integers(0, 5)), np.argwhere(~near))
    return case


def slot_case(seed: int) -> GridCase:
    """Link 1 lies on the centre line of a row (or column) of cells exactly one cell wide, its
    thick radius half a cell less ``eps`` (1e-3 .. 1e-12 m, 0: touching, or below 0: in the
    walls); the distal joints turn in the open beyond; every other cell is occupied or unknown.
    A witness only for eps > 0."""
    rng = np.random.default_rng(seed)
    n = int(rng.choice([2, 3]))
    resolution = float(rng.choice([0.05, 0.1, 0.2]))
    eps = float(rng.choice([1e-3, 1e-6, 1e-9, 1e-12, 0.0, -1e-9]))
    radius = 0.5 * resolution - eps
    lengths = (float(rng.uniform(0.5, 1.0)),) + tuple(float(v) for v in rng.uniform(0.2, 0.5, n - 1))
    arm = Arm(lengths, link_radius=radius)
    yaw = _yaw(rng)
    along = int(rng.integers(4))   # link 1 along the grid's +x, +y, -x or -y
    q1 = yaw + along * math.pi / 2
    start = np.concatenate([[q1], rng.uniform(-0.5, 0.5, n - 1)])
    goal_q = start.copy()
    goal_q[1:] += rng.uniform(-1.0, 1.0, n - 1)
    motion = np.vstack([start, goal_q])
    reach = sum(lengths) + radius
    half = int(math.ceil(reach / resolution)) + 2
    base = np.array([half + float(rng.choice([0.0, 0.5, 0.25])), half + 0.5])
    if along % 2:
        base = base[::-1]
    u, v = base * resolution
    origin = (-(math.cos(yaw) * u - math.sin(yaw) * v), -(math.sin(yaw) * u + math.cos(yaw) * v), yaw)
    shape = (2 * half + 1, 2 * half + 1)
    goal = _tip(arm, goal_q)
    query = Query(tuple(start), (float(goal[0]), float(goal[1])), 0.02)
    case = GridCase("slot", seed, arm, query, np.zeros(shape, dtype=np.int8), resolution, origin,
                    note=f"eps {eps:g}, link 1 along {['+x', '+y', '-x', '-y'][along]} of the grid, yaw {yaw:.4f}")
    near, _ = met_cells(case, motion, np.ones(shape, dtype=bool), step=resolution / 8, slack=True,
                        extra=max(eps, 0.0) / 2)
    case.data = np.where(near, FREE, np.where(rng.random(shape) < 0.7, OCCUPIED, UNKNOWN)).astype(np.int8)
    if eps > 0 and check_trajectory(referee_scene(case, "obstacle"), query, motion).ok:
        case.witness, case.witness_kind = motion, "clear"
    case.extra["eps"] = eps
    return case


def degenerate_case(seed: int) -> GridCase:
    """One-cell maps (the base inside or not), all free, all unknown, all occupied far away,
    and values at the thresholds (occupied_threshold == free_threshold + 1 or not)."""
    rng = np.random.default_rng(seed)
    arm = Arm(tuple(float(v) for v in rng.uniform(0.3, 0.8, 2)), link_radius=float(rng.choice([0.0, 0.02])))
    motion = random_motion(rng, arm, 1, 0.8)
    goal = _tip(arm, motion[-1])
    query = Query(tuple(motion[0]), (float(goal[0]), float(goal[1])), 0.03)
    kind = ["one_cell", "all_free", "all_unknown", "thresholds"][seed % 4]
    reach = sum(arm.link_lengths) + arm.link_radius
    resolution = float(rng.choice([0.05, 0.1, 0.25]))
    yaw = _yaw(rng)
    if kind == "one_cell":
        shape = (1, 1)
        resolution = float(rng.choice([0.1, 2.0 * reach + 1.0, 3.0]))
        u, v = rng.uniform(0, 1, 2) * resolution if rng.random() < 0.7 else (rng.uniform(1.5, 3) * resolution, 0.0)
        origin = (-(math.cos(yaw) * u - math.sin(yaw) * v), -(math.sin(yaw) * u + math.cos(yaw) * v), yaw)
    else:
        shape, origin = frame(rng, reach, resolution, yaw, cover=rng.random() < 0.7)
    case = GridCase(f"degenerate_{kind}", seed, arm, query, np.zeros(shape, dtype=np.int8), resolution, origin)
    if kind == "one_cell":
        case.data[:] = rng.choice([FREE, UNKNOWN, OCCUPIED])
    elif kind == "all_unknown":
        case.data[:] = UNKNOWN
    elif kind == "thresholds":
        free = int(rng.integers(0, 99))
        occupied = free + 1 if rng.random() < 0.5 else int(rng.integers(free + 1, 101))
        case.occupied_threshold, case.free_threshold = occupied, free
        values = np.array([-1, 0, free, min(free + 1, 100), max(occupied - 1, 0), occupied, 100], dtype=np.int8)
        case.data = rng.choice(values, shape).astype(np.int8)
        near, _ = met_cells(case, motion, np.ones(shape, dtype=bool), step=0.005, slack=True, extra=1e-3)
        keep = near & (rng.random(shape) < 0.8)
        case.data[keep] = np.int8(rng.choice([0, free]))
    occupied_mask, unknown_mask = case.classes()
    near, leaves = met_cells(case, motion, np.ones(shape, dtype=bool), step=0.005, slack=True, extra=1e-3)
    if not (near & occupied_mask).any():
        case.witness = motion
        case.witness_kind = "clear" if not (near & unknown_mask).any() and not leaves else "free"
        if not check_trajectory(referee_scene(case, "obstacle" if case.witness_kind == "clear" else "free"), query,
                                motion).ok:
            case.witness = case.witness_kind = None
    return case


def dense_twin(case: GridCase, factor: int, seed: int = 0, speckle: float = 0.05) -> GridCase:
    """Every cell split into ``factor`` x ``factor`` cells, and speckle (occupied and unknown)
    among the fine cells beyond the reach: the same obstacles for the arm."""
    fine = np.repeat(np.repeat(case.data, factor, axis=0), factor, axis=1)
    resolution = case.resolution / factor
    far = ~near_cells(fine.shape, resolution, case.origin, case.reach + 2 * resolution)
    rng = np.random.default_rng(seed)
    speckled = far & (rng.random(fine.shape) < speckle)
    fine[speckled] = rng.choice(np.array([OCCUPIED, UNKNOWN], dtype=np.int8), int(speckled.sum()))
    return replace(case, data=fine, resolution=resolution, family=case.family + f"_x{factor}")


FAMILIES = {
    "speckle": lambda seed: witness_case(seed, "speckle"),
    "edge": lambda seed: witness_case(seed, "edge"),
    "thick": lambda seed: witness_case(seed, "thick"),
    "through": lambda seed: witness_case(seed, "through"),
    "start_unknown": lambda seed: witness_case(seed, "start_unknown"),
    "goal_unknown": lambda seed: witness_case(seed, "goal_unknown"),
    "maze": lambda seed: witness_case(seed, "maze"),
    "beside": lambda seed: witness_case(seed, "beside"),
    "long": lambda seed: witness_case(seed, "long"),
    "random": lambda seed: random_case(seed),
    "hair": hair_case,
    "slot": slot_case,
    "degenerate": degenerate_case,
}


def generated(family: str, count: int, first_seed: int = 0):
    cases, seed = [], first_seed
    while len(cases) < count and seed < first_seed + 20 * count:
        case = FAMILIES[family](seed)
        if case is not None:
            cases.append(case)
        seed += 1
    return cases


# ---- running the planner ------------------------------------------------------------------
def grid_cells(case: GridCase):
    from fibration_ros.core.occupancy_grid import classify, occupancy_grid

    grid = occupancy_grid(case.resolution, case.origin, case.data.shape[1], case.data.shape[0],
                          case.data.reshape(-1))
    return classify(grid, case.occupied_threshold, case.free_threshold)


def plan(case: GridCase, model: str = "two_sided", budget: float = 1.0, resolution=None):
    from fibration_ros.core.resolution import Resolution
    from fibration_ros.planner.unknown_space import UnknownSpacePlanner

    planner = UnknownSpacePlanner(Scene(case.arm, tuple(case.obstacles)), grid_cells(case), model,
                                  resolution or Resolution())
    return planner.plan(case.query, time_budget=budget)


def answer_of(result) -> str:
    if result.status.value == "unknown":
        return f"unknown:{result.unknown_reason.value if result.unknown_reason else None}"
    return result.status.value


def _goal_keys(query: Query) -> dict:
    if query.kind == "joints":
        return {"goal_joints": [float(v) for v in query.goal_joints], "goal_joint_tolerance": query.goal_joint_tolerance}
    if query.kind == "pose":
        return {"goal": {"x": float(query.goal[0]), "y": float(query.goal[1]), "theta": float(query.goal_theta)},
                "goal_tolerance": query.goal_tolerance, "goal_orientation_tolerance": query.goal_orientation_tolerance}
    return {"goal": [float(v) for v in query.goal], "goal_tolerance": query.goal_tolerance}


def _obstacle_keys(obstacle) -> dict:
    if hasattr(obstacle, "radius"):
        return {"name": obstacle.name, "circle": {"center": list(obstacle.center), "radius": obstacle.radius}}
    return {"name": obstacle.name, "polygon": [list(p) for p in obstacle.shell], "holes": [[list(p) for p in h]
                                                                                        for h in obstacle.holes]}


def scenario_yaml(case: GridCase, model: str = "two_sided") -> dict:
    """The case as a scenario mapping with its grid inline."""
    robot = {"link_lengths": list(case.arm.link_lengths), "link_radius": case.arm.link_radius}
    if any(limit is not None for limit in case.arm.joint_limits):
        robot["joint_limits"] = [None if limit is None else list(limit) for limit in case.arm.joint_limits]
    return {"name": f"occ_{case.family}_{case.seed}", "description": case.note, "robot": robot,
            "obstacles": [_obstacle_keys(o) for o in case.obstacles],
            "start": [float(v) for v in case.query.start], **_goal_keys(case.query),
            "occupancy": {"resolution": case.resolution, "origin": [float(v) for v in case.origin],
                          "width": int(case.data.shape[1]), "height": int(case.data.shape[0]),
                          "data": case.data.reshape(-1).tolist(),
                          "occupied_threshold": case.occupied_threshold, "free_threshold": case.free_threshold},
            "unknown_space": model}


# ---- the cells' polygons against the squares ----------------------------------------------------
def polygon_misses(case: GridCase, mask, outer, inner, reach: float) -> list[str]:
    """Is every True square's part within ``reach`` of the base inside the ``outer`` polygons
    (PolygonObstacles), and every ``inner`` polygon inside the union of the True squares? The
    reach disk is taken as an inscribed 256-gon (inside it, so the test asks no more than the
    disk), and 'inside' with a tolerance of 1e-12 m (far below the 1e-9 m margin of the sides)."""
    wrong = []
    squares = cell_squares(mask, case.resolution, case.origin)
    disk = shapely.Point(0.0, 0.0).buffer(reach, quad_segs=64)
    held = shapely.union_all([o.geometry() for o in outer]) if outer else shapely.Polygon()
    wanted = shapely.buffer(shapely.intersection(squares, disk), -1e-12, join_style="mitre")
    wanted = wanted[~shapely.is_empty(wanted)]
    if len(wanted):
        bad = ~shapely.covers(held, wanted)
        if bad.any():
            out = shapely.area(shapely.difference(wanted[bad], held)).max()
            wrong.append(f"{int(bad.sum())} cell squares stick out of the outer polygons (area up to {out:.3g} m^2)")
    if inner:
        union = shapely.buffer(shapely.union_all(squares), 1e-12, join_style="mitre")
        pieces = np.array([o.geometry() for o in inner])
        bad = ~shapely.covers(union, pieces)
        if bad.any():
            out = shapely.area(shapely.difference(pieces[bad], union)).max()
            wrong.append(f"{int(bad.sum())} inner polygons reach outside the cell squares (area up to {out:.3g} m^2)")
    return wrong


# ---- grid updates ---------------------------------------------------------------------------
def updated_case(case: GridCase, seed: int) -> GridCase:
    """The case's grid with a random window of cells changed (a sensor's update): cells turned
    occupied, unknown or free, across the witness too (its kind is then checked again)."""
    rng = np.random.default_rng(seed + 7919)
    data = case.data.copy()
    height, width = data.shape
    rows, columns = sorted(rng.integers(0, height, 2)), sorted(rng.integers(0, width, 2))
    window = np.zeros(data.shape, dtype=bool)
    window[rows[0]:rows[1] + 1, columns[0]:columns[1] + 1] = True
    window &= rng.random(data.shape) < float(rng.choice([0.05, 0.3, 1.0]))
    data[window] = rng.choice(np.array([OCCUPIED, UNKNOWN, FREE], dtype=np.int8), int(window.sum()))
    new = replace(case, data=data, family=case.family + "_updated", witness=None, witness_kind=None)
    if case.witness is not None:
        for kind, model in (("clear", "obstacle"), ("free", "free")):
            if check_trajectory(referee_scene(new, model), new.query, case.witness).ok:
                new.witness, new.witness_kind = case.witness, kind
                break
    return new
