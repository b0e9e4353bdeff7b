"""Scene model: the arm, its obstacles and a planning query, with validation.

Everything the planner consumes passes through here, so bad input is rejected once, with a
message that names the offending field or obstacle (``SceneError``), before any stage runs.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Sequence, Union

import numpy as np
import shapely
from shapely.geometry import Point, Polygon
from shapely.geometry.polygon import orient
from shapely.validation import explain_validity

from fibration_ros.core.kinematics import angle_rounding, tip_position, tip_surely_within

# Coordinates beyond this are rejected: they are almost surely unit errors, and they would
# ruin the floating-point margins the certificates rely on.
MAX_COORDINATE = 1.0e4
# Smaller polygons (m^2) are degenerate: no link could be blocked by them alone.
MIN_AREA = 1.0e-12
# Joint limits beyond this (rad, about 16 turns) are almost surely placeholders or unit errors.
MAX_JOINT_ANGLE = 100.0


class SceneError(ValueError):
    """Invalid scene, obstacle or query; the message says what and where."""


# A tolerance beyond this is refused: far larger ones overflow the goal region's geometry (GEOS
# fails near 1e200 m) and the joint goal's tip relaxation, and none means more than "anywhere".
MAX_TOLERANCE = 1e6


def _tolerance(value: Any, what: str, unit: str) -> float:
    tolerance = _finite(value, what)
    if not 0.0 < tolerance <= MAX_TOLERANCE:
        raise SceneError(f"{what} must be positive and at most {MAX_TOLERANCE:g} {unit}, got {tolerance}")
    return tolerance


def _finite(value: Any, what: str) -> float:
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise SceneError(f"{what} must be a number, got {value!r}") from None
    if not math.isfinite(number):
        raise SceneError(f"{what} must be finite, got {number}")
    return number


def _point(value: Any, what: str) -> tuple[float, float]:
    if not isinstance(value, (list, tuple, np.ndarray)) or len(value) != 2:
        raise SceneError(f"{what} must be a pair [x, y], got {value!r}")
    x, y = (_finite(v, what) for v in value)
    if abs(x) > MAX_COORDINATE or abs(y) > MAX_COORDINATE:
        raise SceneError(f"{what} has a coordinate beyond {MAX_COORDINATE:g}: ({x}, {y})")
    return (x, y)


JointLimit = Union[tuple[float, float], None]


@dataclass(frozen=True)
class Arm:
    """Planar serial arm: base joint at the origin, relative joint angles.

    ``joint_limits`` has one entry per joint: ``(lower, upper)`` in radians, or None for a
    continuous joint (the default for every joint). A limited joint's factor of the
    configuration space is the interval, not a circle: its angle is never wrapped.
    """

    link_lengths: tuple[float, ...]
    joint_names: tuple[str, ...] = ()
    link_radius: float = 0.0
    joint_limits: tuple[JointLimit, ...] = ()

    def __post_init__(self) -> None:
        lengths = tuple(_finite(v, f"link_lengths[{i}]") for i, v in enumerate(self.link_lengths))
        if len(lengths) < 2:
            raise SceneError(f"the arm needs at least 2 links, got {len(lengths)}")
        for i, length in enumerate(lengths):
            if length <= 0.0:
                raise SceneError(f"link_lengths[{i}] must be positive, got {length}")
        names = tuple(self.joint_names) or tuple(f"joint{i + 1}" for i in range(len(lengths)))
        if len(names) != len(lengths):
            raise SceneError(
                f"joint_names has {len(names)} entries but there are {len(lengths)} links")
        if len(set(names)) != len(names) or not all(isinstance(n, str) and n for n in names):
            raise SceneError(f"joint_names must be distinct non-empty strings, got {list(names)}")
        radius = _finite(self.link_radius, "link_radius")
        if radius < 0.0:
            raise SceneError(f"link_radius must be >= 0, got {radius}")
        limits = tuple(self.joint_limits) or (None,) * len(lengths)
        if len(limits) != len(lengths):
            raise SceneError(
                f"joint_limits has {len(limits)} entries but there are {len(lengths)} joints")
        limits = tuple(_joint_limit(limit, names[i]) for i, limit in enumerate(limits))
        object.__setattr__(self, "link_lengths", lengths)
        object.__setattr__(self, "joint_names", names)
        object.__setattr__(self, "link_radius", radius)
        object.__setattr__(self, "joint_limits", limits)

    @property
    def n(self) -> int:
        return len(self.link_lengths)

    @property
    def total_length(self) -> float:
        return float(sum(self.link_lengths))

    @property
    def limited(self) -> np.ndarray:
        """(n,) bool: which joints have limits (the others are continuous)."""
        return np.array([limit is not None for limit in self.joint_limits], dtype=bool)

    @property
    def lower(self) -> np.ndarray:
        """(n,) lower limits, -inf for continuous joints."""
        return np.array([-math.inf if limit is None else limit[0] for limit in self.joint_limits])

    @property
    def upper(self) -> np.ndarray:
        """(n,) upper limits, +inf for continuous joints."""
        return np.array([math.inf if limit is None else limit[1] for limit in self.joint_limits])

    def outside_limits(self, q) -> list[int]:
        """Indices of the joints of configuration ``q`` that lie outside their limits."""
        q = np.asarray(q, dtype=float)
        return [int(i) for i in np.nonzero((q < self.lower) | (q > self.upper))[0]]


def _joint_limit(limit: Any, joint: str) -> JointLimit:
    if limit is None:
        return None
    if not isinstance(limit, (list, tuple, np.ndarray)) or len(limit) != 2:
        raise SceneError(f"joint_limits for '{joint}' must be [lower, upper] or null, got {limit!r}")
    lower = _finite(limit[0], f"joint_limits lower for '{joint}'")
    upper = _finite(limit[1], f"joint_limits upper for '{joint}'")
    if not lower < upper:
        raise SceneError(f"joint_limits for '{joint}' need lower < upper, got [{lower}, {upper}]")
    if max(abs(lower), abs(upper)) > MAX_JOINT_ANGLE:
        raise SceneError(f"joint_limits for '{joint}' go beyond {MAX_JOINT_ANGLE:g} rad: [{lower}, {upper}] "
                         "(use null for a continuous joint)")
    return (lower, upper)


@dataclass(frozen=True)
class Circle:
    """A disk obstacle (centre and radius in m, in the planning frame)."""

    center: tuple[float, float]
    radius: float
    name: str = "circle"

    def geometry(self, grow: float = 0.0, quad_segs: int = 16) -> Polygon:
        """Polygon approximation inscribed in the circle of radius + grow (never larger)."""
        return Point(self.center).buffer(self.radius + grow, quad_segs=quad_segs)


@dataclass(frozen=True)
class PolygonObstacle:
    """A polygon obstacle: one valid shell, optional holes (m, in the planning frame)."""

    shell: tuple[tuple[float, float], ...]
    holes: tuple[tuple[tuple[float, float], ...], ...] = ()
    name: str = "polygon"

    def geometry(self) -> Polygon:
        return Polygon(self.shell, self.holes)


Obstacle = Union[Circle, PolygonObstacle]


def circle_obstacle(center: Any, radius: Any, name: str = "circle") -> Circle:
    c = _point(center, f"obstacle '{name}': center")
    r = _finite(radius, f"obstacle '{name}': radius")
    if r <= 0.0:
        raise SceneError(f"obstacle '{name}': radius must be positive (zero area), got {r}")
    if r > MAX_COORDINATE:
        raise SceneError(f"obstacle '{name}': radius {r} is beyond {MAX_COORDINATE:g}")
    return Circle(center=c, radius=r, name=name)


def _ring(points: Any, what: str) -> tuple[tuple[float, float], ...]:
    if not isinstance(points, (list, tuple, np.ndarray)):
        raise SceneError(f"{what} must be a list of [x, y] points, got {points!r}")
    ring = _fast_ring(points)
    if ring is None:   # some point is malformed: the slow path names it
        ring = tuple(_point(p, f"{what} point {i}") for i, p in enumerate(points))
    if len(ring) > 1 and ring[0] == ring[-1]:
        ring = ring[:-1]  # accept explicitly closed rings
    if len(set(ring)) < 3:
        raise SceneError(f"{what} needs at least 3 distinct points, got {len(set(ring))}")
    return ring


def _fast_ring(points: Any) -> tuple[tuple[float, float], ...] | None:
    """The ring as ``_point`` would check it, in one array operation (a 4096-point polygon: 60 ms
    point by point); None when any point fails, so the point-by-point path gives the message."""
    try:
        xy = np.asarray(points, dtype=float)
    except (TypeError, ValueError):
        return None
    if (xy.ndim != 2 or xy.shape[1] != 2 or not np.isfinite(xy).all()
            or (np.abs(xy) > MAX_COORDINATE).any()
            or not all(isinstance(p, (list, tuple, np.ndarray)) and len(p) == 2 for p in points)):
        return None
    return tuple(map(tuple, xy.tolist()))


def polygon_obstacle(shell: Any, holes: Any = (), name: str = "polygon") -> PolygonObstacle:
    shell_ring = _ring(shell, f"obstacle '{name}'")
    hole_rings = tuple(_ring(h, f"obstacle '{name}' hole {i}") for i, h in enumerate(holes or ()))
    obstacle = PolygonObstacle(shell=shell_ring, holes=hole_rings, name=name)
    # degenerate first: shapely calls a collinear ring a self-intersection, which misleads
    if shapely.multipoints(np.asarray(shell_ring)).convex_hull.area <= MIN_AREA:
        raise SceneError(f"obstacle '{name}' has zero area (its points are collinear or too close)")
    polygon = obstacle.geometry()
    if not polygon.is_valid:
        raise SceneError(f"obstacle '{name}' is not a simple polygon: {explain_validity(polygon)}")
    if polygon.area <= MIN_AREA:
        raise SceneError(f"obstacle '{name}' has zero area (its holes fill it)")
    return obstacle


@dataclass(frozen=True)
class Scene:
    """An arm among obstacles: what a planner plans in. Immutable and comparable, so a changed
    scene is a new value."""

    arm: Arm
    obstacles: tuple[Obstacle, ...] = ()

    @property
    def circles(self) -> tuple[Circle, ...]:
        return tuple(o for o in self.obstacles if isinstance(o, Circle))

    @property
    def polygons(self) -> tuple[PolygonObstacle, ...]:
        return tuple(o for o in self.obstacles if isinstance(o, PolygonObstacle))


GOAL_KINDS = ("point", "pose", "joints")
# the default tolerances of the goal kinds (the node's parameters of the same names)
DEFAULT_GOAL_TOLERANCE = 0.02
DEFAULT_GOAL_ORIENTATION_TOLERANCE = 0.02
DEFAULT_GOAL_JOINT_TOLERANCE = 0.01


def wrap_angle(angle):
    """The angle in [-pi, pi) (broadcast)."""
    return (np.asarray(angle, dtype=float) + math.pi) % (2 * math.pi) - math.pi


@dataclass(frozen=True)
class Query:
    """From ``start`` (one angle per joint, rad) to a goal of one of three kinds (``kind``):

    - ``point`` (the default): any arm whose tip lies within ``goal_tolerance`` (m) of ``goal``
      (x, y); ``Query(start, goal, tolerance)`` as always;
    - ``pose`` (``goal_theta`` set): the tip within ``goal_tolerance`` of ``goal`` and the last
      link's absolute angle (q_1 + .. + q_n) within ``goal_orientation_tolerance`` (rad) of
      ``goal_theta``, modulo 2 pi (``Query.pose``);
    - ``joints`` (``goal_joints`` set, ``goal`` None): every joint within
      ``goal_joint_tolerance`` (rad) of its target, continuous joints modulo 2 pi
      (``Query.joints``); a limited joint must also stay inside its limits, as everywhere.

    Construction refuses non-finite values and tolerances that are not positive."""

    start: tuple[float, ...]
    goal: tuple[float, float] | None
    goal_tolerance: float = DEFAULT_GOAL_TOLERANCE
    goal_theta: float | None = None
    goal_orientation_tolerance: float = DEFAULT_GOAL_ORIENTATION_TOLERANCE
    goal_joints: tuple[float, ...] | None = None
    goal_joint_tolerance: float = DEFAULT_GOAL_JOINT_TOLERANCE

    def __post_init__(self) -> None:
        start = tuple(_finite(v, f"start[{i}]") for i, v in enumerate(self.start))
        tolerance = _tolerance(self.goal_tolerance, "goal_tolerance", "m")
        orientation_tolerance = _tolerance(self.goal_orientation_tolerance, "goal_orientation_tolerance", "rad")
        joint_tolerance = _tolerance(self.goal_joint_tolerance, "goal_joint_tolerance", "rad")
        joints = self.goal_joints
        if joints is not None:
            if self.goal is not None or self.goal_theta is not None:
                raise SceneError("a joint-configuration goal (goal_joints) cannot also have a tip goal (goal)")
            if not isinstance(joints, (list, tuple, np.ndarray)) or not len(joints):
                raise SceneError(f"goal_joints must be a list of joint angles, got {joints!r}")
            joints = tuple(_finite(v, f"goal_joints[{i}]") for i, v in enumerate(joints))
            if max(abs(v) for v in joints) > MAX_JOINT_ANGLE:
                raise SceneError(f"goal_joints go beyond {MAX_JOINT_ANGLE:g} rad: {list(joints)}")
            goal = None
        else:
            if self.goal is None:
                raise SceneError("a query needs a goal: a tip point, a tip pose or goal_joints")
            goal = _point(self.goal, "goal")
        theta = self.goal_theta
        if theta is not None:
            theta = _finite(theta, "goal theta")
            if abs(theta) > MAX_JOINT_ANGLE:
                raise SceneError(f"goal theta {theta} is beyond {MAX_JOINT_ANGLE:g} rad")
        object.__setattr__(self, "start", start)
        object.__setattr__(self, "goal", goal)
        object.__setattr__(self, "goal_tolerance", tolerance)
        object.__setattr__(self, "goal_theta", theta)
        object.__setattr__(self, "goal_orientation_tolerance", orientation_tolerance)
        object.__setattr__(self, "goal_joints", joints)
        object.__setattr__(self, "goal_joint_tolerance", joint_tolerance)

    @classmethod
    def pose(cls, start, x: float, y: float, theta: float, goal_tolerance: float = DEFAULT_GOAL_TOLERANCE,
             goal_orientation_tolerance: float = DEFAULT_GOAL_ORIENTATION_TOLERANCE) -> "Query":
        """A tip-pose goal: the tip at (x, y), the last link at absolute angle ``theta``."""
        return cls(tuple(start), (x, y), goal_tolerance, goal_theta=theta,
                   goal_orientation_tolerance=goal_orientation_tolerance)

    @classmethod
    def joints(cls, start, goal_joints, goal_joint_tolerance: float = DEFAULT_GOAL_JOINT_TOLERANCE) -> "Query":
        """A joint-configuration goal."""
        return cls(tuple(start), None, goal_joints=tuple(goal_joints), goal_joint_tolerance=goal_joint_tolerance)

    @property
    def kind(self) -> str:
        """``point``, ``pose`` or ``joints``."""
        if self.goal_joints is not None:
            return "joints"
        return "point" if self.goal_theta is None else "pose"

    def check_against(self, arm: Arm) -> None:
        if len(self.start) != arm.n:
            raise SceneError(f"start has {len(self.start)} joint values but the arm has {arm.n}")
        if self.goal_joints is not None and len(self.goal_joints) != arm.n:
            raise SceneError(f"goal_joints has {len(self.goal_joints)} joint values but the arm has {arm.n}")

    def tip_relaxation(self, arm: Arm) -> "Query":
        """The point query every goal of this query satisfies: itself for a point goal, the tip
        point and its tolerance for a pose goal, and for a joint goal the tip of the goal
        configuration with the farthest the tip can move inside the tolerance box (turning
        joint j by at most t moves the tip by at most t |tip - joint j| <= t (l_j + .. + l_n),
        and the moves add up), plus 1e-9 m for rounding. Whatever proves this point query
        infeasible proves the query infeasible: its goal set holds the query's."""
        if self.kind == "point":
            return self
        if self.kind == "pose":
            return Query(self.start, self.goal, self.goal_tolerance)
        tip = tip_position(arm.link_lengths, np.asarray(self.goal_joints, dtype=float))
        reach = float(np.cumsum(np.asarray(arm.link_lengths)[::-1]).sum())
        tolerance = self.goal_joint_tolerance * reach * (1 + 1e-12) + 1e-9
        # no tip lies farther than twice the arm's length from the goal configuration's tip: a
        # larger disk holds no more goals
        tolerance = min(tolerance, 2.0 * arm.total_length * (1 + 1e-12) + 1e-9)
        return Query(self.start, (float(tip[0]), float(tip[1])), tolerance)

    def reached(self, arm: Arm, q) -> np.ndarray:
        """(...,) bool: does configuration ``q`` surely satisfy the goal (the answer's own test)?
        Each float test clears its tolerance by its rounding (``tip_surely_within``,
        ``angle_rounding``), so the exact kinematics of the float angles satisfies it too."""
        q = np.asarray(q, dtype=float)
        if self.kind == "joints":
            target = np.asarray(self.goal_joints)
            delta = q - target
            delta = np.where(arm.limited, delta, wrap_angle(delta))
            slack = angle_rounding(np.abs(q) + np.abs(target))
            return (np.abs(delta) <= self.goal_joint_tolerance - slack).all(axis=-1)
        near = tip_surely_within(arm.link_lengths, q, self.goal, self.goal_tolerance)
        if self.kind == "point":
            return near
        angle = np.abs(wrap_angle(q.sum(axis=-1) - self.goal_theta))
        slack = angle_rounding(q.shape[-1] * np.abs(q).sum(axis=-1) + abs(self.goal_theta))
        return near & (angle <= self.goal_orientation_tolerance - slack)

    def describe(self) -> str:
        """The goal in words, e.g. for messages: ``goal (x, y)``, ``pose goal (x, y, theta)``,
        ``joint goal [q1, ..]``."""
        if self.kind == "joints":
            return "joint goal [" + ", ".join(f"{v:g}" for v in self.goal_joints) + "]"
        if self.kind == "pose":
            return f"pose goal ({self.goal[0]:g}, {self.goal[1]:g}, theta {self.goal_theta:g})"
        return f"goal ({self.goal[0]:g}, {self.goal[1]:g})"


def parse_goal(data: dict, start: tuple) -> Query:
    """The query of a scenario mapping: ``goal: [x, y]`` (a tip point), ``goal: {x, y, theta}``
    (a tip pose) or ``goal_joints: [..]`` (a joint configuration), with ``goal_tolerance``,
    ``goal_orientation_tolerance`` and ``goal_joint_tolerance``; a tolerance that does not apply
    to the goal's kind is refused (it would be silently ignored)."""
    has_goal, has_joints = "goal" in data, "goal_joints" in data
    if has_goal and has_joints:
        raise SceneError("a scenario has either 'goal' (a tip point or pose) or 'goal_joints', not both")
    if not (has_goal or has_joints):
        raise SceneError("scenario is missing 'goal' (or 'goal_joints')")
    tolerances = {key: data[key] for key in ("goal_tolerance", "goal_orientation_tolerance", "goal_joint_tolerance")
                  if key in data}
    if has_joints:
        for key in ("goal_tolerance", "goal_orientation_tolerance"):
            if key in tolerances:
                raise SceneError(f"'{key}' applies to a tip goal ('goal'), not to 'goal_joints' "
                                 f"(use goal_joint_tolerance)")
        joints = data["goal_joints"]
        if not isinstance(joints, (list, tuple)):
            raise SceneError(f"goal_joints must be a list of joint angles (rad), got {joints!r}")
        return Query.joints(start, joints, tolerances.get("goal_joint_tolerance", DEFAULT_GOAL_JOINT_TOLERANCE))
    if "goal_joint_tolerance" in tolerances:
        raise SceneError("'goal_joint_tolerance' applies to 'goal_joints', not to a tip goal")
    goal = data["goal"]
    tolerance = tolerances.get("goal_tolerance", DEFAULT_GOAL_TOLERANCE)
    if isinstance(goal, dict):
        keys = set(goal)
        if keys != {"x", "y", "theta"}:
            raise SceneError(f"a pose goal is {{x: .., y: .., theta: ..}} (theta: the last link's absolute "
                             f"angle, rad), got keys {sorted(map(str, keys))}")
        return Query.pose(start, goal["x"], goal["y"], goal["theta"], tolerance,
                          tolerances.get("goal_orientation_tolerance", DEFAULT_GOAL_ORIENTATION_TOLERANCE))
    if "goal_orientation_tolerance" in tolerances:
        raise SceneError("'goal_orientation_tolerance' applies to a pose goal ({x, y, theta}), not to a point goal")
    return Query(start, goal, tolerance)


@dataclass(frozen=True)
class Scenario:
    """A scene and a query as a scenario file describes them, with the answer it expects
    (``expect``, or None) and the file it came from."""

    name: str
    scene: Scene
    query: Query
    description: str = ""
    expect: str | None = None
    source: str = field(default="", compare=False)
    # an occupancy grid beside the obstacles (core/scenario_occupancy.ScenarioOccupancy), or None
    occupancy: Any = field(default=None, compare=False)


def parse_obstacle(entry: Any, index: int) -> Obstacle:
    if not isinstance(entry, dict):
        raise SceneError(f"obstacles[{index}] must be a mapping, got {entry!r}")
    name = str(entry.get("name", f"obstacles[{index}]"))
    if "circle" in entry:
        spec = entry["circle"]
        if not isinstance(spec, dict) or "center" not in spec or "radius" not in spec:
            raise SceneError(f"obstacle '{name}': circle needs center and radius")
        return circle_obstacle(spec["center"], spec["radius"], name)
    if "polygon" in entry:
        return polygon_obstacle(entry["polygon"], entry.get("holes", ()), name)
    raise SceneError(f"obstacle '{name}' must be a 'circle' or a 'polygon', got keys {sorted(entry)}")


def parse_obstacles(entries: Any) -> tuple[Obstacle, ...]:
    if entries is None:
        return ()
    if not isinstance(entries, list):
        raise SceneError(f"obstacles must be a list, got {type(entries).__name__}")
    return tuple(parse_obstacle(e, i) for i, e in enumerate(entries))


def parse_arm(robot: Any) -> Arm:
    if not isinstance(robot, dict) or "link_lengths" not in robot:
        raise SceneError("robot must be a mapping with link_lengths")
    lengths = robot["link_lengths"]
    if not isinstance(lengths, (list, tuple)):
        raise SceneError(f"link_lengths must be a list, got {lengths!r}")
    # absent or null: every joint continuous; a list must have one entry per joint (Arm checks)
    limits = robot.get("joint_limits")
    if limits is None:
        limits = ()
    elif not isinstance(limits, (list, tuple)) or not limits:
        raise SceneError(f"joint_limits must be a list with one entry per joint ([lower, upper] or null), "
                         f"got {limits!r}")
    return Arm(tuple(lengths), tuple(robot.get("joint_names") or ()),
               robot.get("link_radius", 0.0) or 0.0, tuple(limits))


def parse_scenario(data: Any, source: str = "") -> Scenario:
    if not isinstance(data, dict):
        raise SceneError("a scenario must be a YAML mapping")
    for key in ("robot", "start"):
        if key not in data:
            raise SceneError(f"scenario is missing '{key}'")
    arm = parse_arm(data["robot"])
    if not isinstance(data["start"], (list, tuple)):
        raise SceneError(f"start must be a list of joint angles, got {data['start']!r}")
    query = parse_goal(data, tuple(data["start"]))
    query.check_against(arm)
    expect = data.get("expect")
    if expect is not None and expect not in ("feasible", "infeasible"):
        raise SceneError(f"expect must be 'feasible' or 'infeasible', got {expect!r}")
    from fibration_ros.core.scenario_occupancy import parse_occupancy   # its keys' own module
    return Scenario(name=str(data.get("name", Path(source).stem or "scenario")),
                    scene=Scene(arm, parse_obstacles(data.get("obstacles"))), query=query,
                    description=str(data.get("description", "")), expect=expect, source=source,
                    occupancy=parse_occupancy(data, source))


def load_scenario(path: str | Path) -> Scenario:
    import yaml  # only the file front end needs YAML

    path = Path(path)
    try:
        text = path.read_text()
    except OSError as error:
        raise SceneError(f"cannot read scenario {path}: {error.strerror or error}") from None
    # libyaml's loader where PyYAML was built with it: a 2 MB scenario (16 polygons of 4096
    # points) loads in 2.6 s instead of the pure-Python loader's 11.6 s; both are safe loaders
    loader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
    try:
        data = yaml.load(text, Loader=loader)
    except yaml.YAMLError as error:
        raise SceneError(f"scenario {path} is not valid YAML: {error}".splitlines()[0]) from None
    return parse_scenario(data, str(path))


# distances from coordinates are taken down by this, relative to their magnitude, plus 1e-9 m:
# a float hypot or point-segment distance is off by a few units of roundoff
_DISTANCE_SLACK = 1e-12


def base_distance_bound(obstacle: Obstacle) -> float:
    """A lower bound (>= 0) on the distance from the base (the origin) to the closed obstacle,
    from its coordinates alone (no shapely geometry, a few microseconds per thousand vertices).

    A circle: its centre's distance less its radius. A polygon: when the origin lies outside
    its shell's bounding box it lies outside the polygon, whose distance is then that to the
    shell's edges; otherwise 0 (the polygon may hold the base: nothing is claimed). Each is
    taken down by the float rounding, so the bound errs low: callers that drop obstacles beyond
    some radius by it keep every obstacle that comes within that radius.
    """
    if isinstance(obstacle, Circle):
        (x, y), radius = obstacle.center, obstacle.radius
        scale = abs(x) + abs(y) + radius
        return max(0.0, math.hypot(x, y) - radius - _DISTANCE_SLACK * scale - 1e-9)
    shell = np.asarray(obstacle.shell, dtype=float)
    low, high = shell.min(axis=0), shell.max(axis=0)
    if (low <= 0.0).all() and (high >= 0.0).all():
        return 0.0
    following = np.roll(shell, -1, axis=0)
    direction = following - shell
    squared = np.einsum("ij,ij->i", direction, direction)
    # the foot of the perpendicular from the origin, clamped to each edge
    t = np.clip(-np.einsum("ij,ij->i", shell, direction) / np.where(squared > 0, squared, 1.0), 0.0, 1.0)
    foot = shell + t[:, None] * direction
    distance = float(np.hypot(foot[:, 0], foot[:, 1]).min())
    return max(0.0, distance - _DISTANCE_SLACK * float(np.abs(shell).max()) * 4 - 1e-9)


def obstacle_union(obstacles: Sequence[Obstacle], grow: float = 0.0, within: float = math.inf):
    """Union of the obstacles grown by ``grow`` >= 0, approximated from inside.

    A polygon grown by g is the polygon, the rectangles of width g on the outer side of its edges
    and the disks of radius g at its convex corners; each disk (and each circle obstacle) is
    replaced by an inscribed regular polygon, slightly shrunk so that rounded vertices stay
    inside. So every piece, and the union, lies in the true offset: an inner approximation, the
    side certificates need (shapely's positive buffer is not one: it fills shallow pockets).

    ``within``: only the union's part in the closed disk of that radius about the origin is
    asked for. A rectangle or corner disk lies within g of its edge or corner, so one whose edge
    (corner) is farther than ``within`` + g from the origin does not meet that disk and is left
    out (pieces are dropped whole, never cut: the union inside the disk is unchanged, and the
    result stays an inner approximation everywhere).
    """
    inset = 1.0 - 1e-12   # relative: vertices computed with cos/sin may sit an ulp outside
    shapes = []
    for obstacle in obstacles:
        if isinstance(obstacle, Circle):
            shapes.append(_inscribed_polygon(obstacle.center, (obstacle.radius + grow) * inset))
            continue
        polygon = orient(obstacle.geometry(), 1.0)
        shapes.append(polygon)
        if grow <= 0:
            continue
        for ring in [polygon.exterior, *polygon.interiors]:
            xy = np.asarray(ring.coords)[:-1]
            following = np.roll(xy, -1, axis=0)
            direction = following - xy
            length = np.hypot(direction[:, 0], direction[:, 1])
            keep = length > 0
            if math.isfinite(within):
                keep &= _edge_distance_bound(xy, following) <= within + grow
            # exterior CCW, holes CW: the obstacle is on the left, outward is to the right
            outward = np.stack([direction[keep, 1], -direction[keep, 0]], axis=1) / length[keep, None]
            offset = grow * inset * outward
            shapes.extend(shapely.polygons(np.stack([xy[keep], following[keep], following[keep] + offset,
                                                     xy[keep] + offset], axis=1)))
            into = xy - np.roll(xy, 1, axis=0)
            convex = into[:, 0] * direction[:, 1] - into[:, 1] * direction[:, 0] > 0
            if math.isfinite(within):
                convex &= np.hypot(xy[:, 0], xy[:, 1]) * (1 - 4 * _DISTANCE_SLACK) - 1e-9 <= within + grow
            shapes.extend(_inscribed_polygon(corner, grow * inset) for corner in xy[convex])
    return shapely.union_all(shapes) if shapes else Polygon()


def _inscribed_polygon(center, radius: float, vertices: int = 64) -> Polygon:
    angle = np.arange(vertices) * (2 * math.pi / vertices)
    return Polygon(np.asarray(center) + radius * np.stack([np.cos(angle), np.sin(angle)], axis=1))


def _edge_distance_bound(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(E,) lower bounds on the distances from the origin to the segments a[i] b[i]: every point
    of a segment lies within half its length of its nearer end (taken down for rounding)."""
    ends = np.minimum(np.hypot(a[:, 0], a[:, 1]), np.hypot(b[:, 0], b[:, 1]))
    return (ends - 0.5 * np.hypot(*(b - a).T)) * (1 - 4 * _DISTANCE_SLACK) - 1e-9
