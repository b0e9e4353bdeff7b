"""Seeded occupancy maps of 3R workcells as a sensor beside the arm would leave them: occupied
blobs, the unknown shadows they cast from the sensor, and what lies beyond its range. Each
family is built for one two-sided class (the tests hold it against ``occupancy_oracle``):

- ``clear``: blobs away from the arm; a motion clear of every occupied and unknown cell exists;
- ``ring``: the goal inside a closed ring of occupied cells: no motion even with unknown free;
- ``pinned``: posts of occupied cells either side of link 1 and the goal behind the base: link 1
  cannot turn there, unknown space or not;
- ``gated``: the goal inside a ring whose opening towards the arm is unknown cells: a motion
  only through them;
- ``half_pinned``: like ``pinned``, but the posts on one side are unknown cells: link 1 turns
  only through them.

``dense_twin`` splits every cell into finer ones and adds speckle beyond the arm's reach: the
same obstacles within the reach. ``write_map`` saves a grid as a map_server map (trinary P5 PGM);
``squares_scene`` gives cells as the message defines their squares, for the independent checker.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

import shapely

from fibration_ros.core.scene import Arm, PolygonObstacle, Query, Scene

FAMILIES = {"clear": "feasible", "ring": "infeasible", "pinned": "infeasible", "gated": "unknown",
            "half_pinned": "unknown"}
LINKS = (1.0, 0.8, 0.6)
LINK_RADIUS = 0.02
RESOLUTION = 0.1
HALF_WIDTH = 28          # cells either side of the base: the grid covers [-2.8, 2.8] m about it
OCCUPIED, FREE, UNKNOWN = 100, 0, -1


def _frame(yaw: float, resolution: float = RESOLUTION, half_width: int = HALF_WIDTH):
    """The origin (x, y, yaw) that puts the base at the grid's centre, and the cell centres (m)."""
    side = 2 * half_width
    centre = half_width * resolution
    origin = (-(math.cos(yaw) * centre - math.sin(yaw) * centre), -(math.sin(yaw) * centre + math.cos(yaw) * centre),
              yaw)
    u = (np.arange(side) + 0.5) * resolution
    gu, gv = np.meshgrid(u, u)   # (rows, columns): gv along rows (y of the grid), gu along columns
    x = origin[0] + math.cos(yaw) * gu - math.sin(yaw) * gv
    y = origin[1] + math.sin(yaw) * gu + math.cos(yaw) * gv
    return origin, x, y


def _joints(q):
    phi = np.cumsum(q)
    steps = np.asarray(LINKS)[:, None] * np.stack([np.cos(phi), np.sin(phi)], axis=1)
    return np.vstack([np.zeros(2), np.cumsum(steps, axis=0)])


def _arm_distance(x, y, q):
    """Distance of every point (x, y) to the arm at q."""
    points = _joints(q)
    best = np.full(x.shape, np.inf)
    for a, b in zip(points[:-1], points[1:]):
        ab = b - a
        t = np.clip(((x - a[0]) * ab[0] + (y - a[1]) * ab[1]) / (ab @ ab), 0, 1)
        best = np.minimum(best, np.hypot(x - a[0] - t * ab[0], y - a[1] - t * ab[1]))
    return best


def _shadows(occupied, origin, sensor, sensor_range, resolution=RESOLUTION):
    """Cells the sensor cannot see: an occupied cell lies on the ray to them, or they are out of
    its range (ray cast in the grid's own frame, cell units)."""
    height, width = occupied.shape
    yaw = origin[2]
    dx, dy = sensor[0] - origin[0], sensor[1] - origin[1]
    su = (math.cos(yaw) * dx + math.sin(yaw) * dy) / resolution
    sv = (-math.sin(yaw) * dx + math.cos(yaw) * dy) / resolution
    cu, cv = np.meshgrid(np.arange(width) + 0.5, np.arange(height) + 0.5)
    steps = int(2 * math.hypot(width, height))
    hidden = np.zeros(occupied.shape, dtype=bool)
    for t in np.linspace(0.0, 1.0, steps, endpoint=False)[1:]:
        u, v = su + t * (cu - su), sv + t * (cv - sv)
        column, row = np.floor(u).astype(int), np.floor(v).astype(int)
        inside = (column >= 0) & (column < width) & (row >= 0) & (row < height)
        own = (column == np.floor(cu)) & (row == np.floor(cv))
        blocked = np.zeros(occupied.shape, dtype=bool)
        blocked[inside] = occupied[row[inside], column[inside]]
        hidden |= blocked & ~own
    far = np.hypot(cu - su, cv - sv) * resolution > sensor_range
    return (hidden | far) & ~occupied


def _direction(angle):
    return np.array([math.cos(angle), math.sin(angle)])


def _disks(x, y, centres_radii):
    mask = np.zeros(x.shape, dtype=bool)
    for (cx, cy), radius in centres_radii:
        mask |= np.hypot(x - cx, y - cy) <= radius
    return mask


def _blobs(rng, count, keep_clear, x, y):
    """Occupied disks 0.15-0.35 m across, wherever they leave ``keep_clear`` (a mask) alone."""
    mask = np.zeros(x.shape, dtype=bool)
    for _ in range(count):
        centre = _direction(rng.uniform(-math.pi, math.pi)) * rng.uniform(0.6, 2.6)
        blob = _disks(x, y, [(centre, rng.uniform(0.15, 0.35))])
        if not (blob & keep_clear).any():
            mask |= blob
    return mask


def _ring(x, y, centre, radius, thickness=0.3):
    return np.abs(np.hypot(x - centre[0], y - centre[1]) - radius) <= thickness / 2


def _posts(x, y, start):
    """Occupied disks either side of link 1, at 60 % of its length, 6 cm from it."""
    along = 0.6 * LINKS[0] * _direction(start[0])
    across = (LINK_RADIUS + 0.2) * _direction(start[0] + math.pi / 2)
    return _disks(x, y, [(along + across, 0.14)]), _disks(x, y, [(along - across, 0.14)])


def _gated_ring(x, y, goal, rng):
    """A ring about the goal, and the part of it (the gate) facing the base."""
    ring = _ring(x, y, goal, rng.uniform(0.35, 0.45))
    toward = math.atan2(-goal[1], -goal[0]) + rng.uniform(-0.4, 0.4)
    bearing = np.arctan2(y - goal[1], x - goal[0])
    gate = ring & (np.abs((bearing - toward + math.pi) % (2 * math.pi) - math.pi) <= 0.8)
    return ring & ~gate, gate


def _family_cells(family, rng, x, y, start):
    """The goal and the (occupied, unknown) cells that make the family's class."""
    occupied, unknown = np.zeros(x.shape, dtype=bool), np.zeros(x.shape, dtype=bool)
    if family in ("pinned", "half_pinned"):
        goal = _direction(start[0] + math.pi + rng.uniform(-0.6, 0.6)) * rng.uniform(1.2, 2.2)
        left, right = _posts(x, y, start)
        occupied |= left
        (unknown if family == "half_pinned" else occupied)[right] = True
        return goal, occupied, unknown
    goal = _direction(rng.uniform(-math.pi, math.pi)) * rng.uniform(1.0, 2.0)
    if family in ("ring", "gated"):
        ring, gate = _gated_ring(x, y, goal, rng)
        occupied |= ring
        (unknown if family == "gated" else occupied)[gate] = True
    elif family != "clear":
        raise ValueError(f"unknown map family {family!r}")
    return goal, occupied, unknown


def generated_map(family: str, seed: int):
    """(arm, query, data, resolution, origin): ``data`` (height, width) int8 values, row 0 at the
    origin (x, y, yaw); None when the draw gives no valid scene (a cell near the start arm or
    the goal)."""
    rng = np.random.default_rng(seed)
    yaw = 0.0 if rng.random() < 0.5 else float(rng.uniform(-math.pi, math.pi))
    origin, x, y = _frame(yaw)
    start = rng.uniform(-math.pi, math.pi, 3)
    goal, occupied, unknown = _family_cells(family, rng, x, y, start)
    keep_clear = (_arm_distance(x, y, start) <= LINK_RADIUS + 0.3) | (np.hypot(x - goal[0], y - goal[1]) <= 0.8)
    blobs = _blobs(rng, int(rng.integers(3, 7)), keep_clear, x, y)
    sensor = _direction(rng.uniform(-math.pi, math.pi)) * rng.uniform(2.4, 2.7)
    # the family's own cells were seen from elsewhere: only the blobs cast shadows
    unknown |= _shadows(blobs, origin, sensor, rng.uniform(4.0, 6.0))
    occupied |= blobs
    unknown &= ~occupied
    blocked = occupied | unknown
    if ((_arm_distance(x[blocked], y[blocked], start) <= LINK_RADIUS + 0.1).any()
            or (np.hypot(x[blocked] - goal[0], y[blocked] - goal[1]) <= 0.15).any()):
        return None
    data = np.where(occupied, OCCUPIED, np.where(unknown, UNKNOWN, FREE)).astype(np.int8)
    query = Query(tuple(float(v) for v in start), (float(goal[0]), float(goal[1])), 0.05)
    return Arm(LINKS, link_radius=LINK_RADIUS), query, data, RESOLUTION, origin


def generated_maps(family: str, count: int, first_seed: int = 0):
    """The first ``count`` valid maps of a family, with their seeds."""
    maps, seed = [], first_seed
    while len(maps) < count:
        drawn = generated_map(family, seed)
        if drawn is not None:
            maps.append((seed, drawn))
        seed += 1
    return maps


def dense_twin(data, resolution, factor: int, reach: float, origin, seed: int = 0, speckle: float = 0.02):
    """The same map with every cell split into ``factor`` x ``factor`` cells, and a share
    ``speckle`` of the fine cells farther than ``reach`` + a cell from the base made occupied or
    unknown at random (where no link can meet them): the same obstacles within the reach."""
    fine = np.repeat(np.repeat(np.asarray(data, dtype=np.int8), factor, axis=0), factor, axis=1)
    step = resolution / factor
    rows, columns = np.indices(fine.shape)
    yaw = origin[2]
    u, v = (columns + 0.5) * step, (rows + 0.5) * step
    x = origin[0] + math.cos(yaw) * u - math.sin(yaw) * v
    y = origin[1] + math.sin(yaw) * u + math.cos(yaw) * v
    rng = np.random.default_rng(seed)
    speckled = (np.hypot(x, y) > reach + 2 * resolution) & (rng.random(fine.shape) < speckle)
    fine[speckled] = rng.choice(np.array([OCCUPIED, UNKNOWN], dtype=np.int8), int(speckled.sum()))
    return fine, step


def write_map(folder: Path, name: str, data, resolution, origin, free_thresh=0.196, negate=False):
    """A map_server map: ``name``.yaml and ``name``.pgm (trinary: 0 occupied, 254 free, 205
    unknown; the image's top row is the grid's last). Returns the YAML's path."""
    data = np.asarray(data)
    grey = np.where(data == OCCUPIED, 0, np.where(data == UNKNOWN, 205, 254)).astype(np.uint8)
    if negate:
        grey = np.where(data == UNKNOWN, 205, 255 - grey).astype(np.uint8)
    image = grey[::-1]
    folder = Path(folder)
    (folder / f"{name}.pgm").write_bytes(f"P5\n{image.shape[1]} {image.shape[0]}\n255\n".encode() + image.tobytes())
    (folder / f"{name}.yaml").write_text(
        f"image: {name}.pgm\nmode: trinary\nresolution: {resolution!r}\norigin: [{origin[0]!r}, {origin[1]!r}, "
        f"{origin[2]!r}]\nnegate: {int(negate)}\noccupied_thresh: 0.65\nfree_thresh: {free_thresh!r}\n")
    return folder / f"{name}.yaml"


def cell_squares(mask, resolution, origin) -> np.ndarray:
    """The True cells of ``mask`` ((height, width), row 0 at ``origin`` = (x, y, yaw)) as the
    squares the message defines, in the plane: no code of the planner's conversion."""
    rows, columns = np.nonzero(mask)
    x, y, yaw = origin
    corners = np.stack([np.stack([columns + du, rows + dv], axis=1) for du, dv in ((0, 0), (1, 0), (1, 1), (0, 1))],
                       axis=1) * resolution
    plane = np.stack([x + math.cos(yaw) * corners[..., 0] - math.sin(yaw) * corners[..., 1],
                      y + math.sin(yaw) * corners[..., 0] + math.cos(yaw) * corners[..., 1]], axis=-1)
    return shapely.polygons(plane)


def squares_scene(arm, mask, resolution, origin) -> Scene:
    """The arm among the union (shapely's) of those squares, for the independent checker."""
    union = shapely.union_all(cell_squares(mask, resolution, origin))
    return Scene(arm, tuple(PolygonObstacle(tuple(p.exterior.coords[:-1]),
                                            tuple(tuple(h.coords[:-1]) for h in p.interiors))
                            for p in shapely.get_parts(union)))
