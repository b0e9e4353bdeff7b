"""Scene model: the arm, its obstacles and a planning query, with validation of their values.

Everything the planner consumes passes through these types, so bad input is rejected once, with
a message that names the offending field or obstacle (``SceneError``), before any stage runs.
The scenario file that describes them is read by ``core/scenario_file``; the obstacles' unions
and distance bounds are ``core/obstacle_union``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Union

import numpy as np
import shapely
from shapely.geometry import Point, Polygon
from shapely.validation import explain_validity

from fibration_ros.core.kinematics import angle_rounding, tip_position, tip_surely_within, wrap_angle

# Coordinates beyond this are rejected: they are almost surely unit errors, and they would
# ruin the floating-point margins the certificates rely on.
MAX_COORDINATE = 1.0e4
# Smaller polygons (m^2) are degenerate: no link could be blocked by them alone.
MIN_AREA = 1.0e-12
# Joint limits beyond this (rad, about 16 turns) are almost surely placeholders or unit errors.
MAX_JOINT_ANGLE = 100.0
# An arm longer than this in all (m) is refused. Its joints lie at most this far from the base,
# where the rounding of the certificates' arcs and distances (about 1e-10 m at 1e5 m) stays
# inside their margins (geometry.GEOMETRIC_MARGIN, 1e-9 m), and every goal disk derived from the
# arm (a joint goal's tip relaxation, a pose goal's wrist) stays within MAX_TOLERANCE.
MAX_ARM_LENGTH = 1.0e5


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
        if sum(lengths) > MAX_ARM_LENGTH:
            raise SceneError(f"the arm is {sum(lengths):g} m long in all (link_lengths {list(lengths)}), beyond "
                             f"{MAX_ARM_LENGTH:g} m")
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
        # from arrays: a 4096-point ring from tuples took 5 ms, from an array 1.3 ms
        return Polygon(np.asarray(self.shell), [np.asarray(hole) for hole in self.holes])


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
        return Query.covering(self.start, tip, tolerance, arm.total_length)

    @classmethod
    def covering(cls, start, centre, radius: float, reach: float) -> "Query":
        """A point query whose goal disk holds every point within ``reach`` of the base that lies
        within ``radius`` of ``centre``, within the bounds a Query keeps, for goals derived from
        the user's (which may lie past them: a 12 km arm's tip, a pose's wrist): the disk itself
        where it fits; a centre beyond MAX_COORDINATE pulled in towards the base, the radius
        grown by as far as it moved (that disk holds the first); a disk holding the whole reach
        disk replaced by the reach disk (the same points within reach). The goal set only grows
        where the arm can be, so a proof for it is a proof for the disk, never more."""
        centre = np.asarray(centre, dtype=float)
        farthest = float(np.abs(centre).max())
        if farthest > MAX_COORDINATE:
            inner = centre * (MAX_COORDINATE * (1 - 1e-12) / farthest)
            radius = (radius + float(np.hypot(*(centre - inner)))) * (1 + 1e-12) + 1e-9
            centre = inner
        if radius >= float(np.hypot(*centre)) + reach:
            return cls(tuple(start), (0.0, 0.0), reach * (1 + 1e-12) + 1e-9)
        return cls(tuple(start), (float(centre[0]), float(centre[1])), radius)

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
