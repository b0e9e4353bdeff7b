"""Corner blends: where the verified polyline turns, the arm turns without stopping.

The polyline's pieces are its runs of collinear segments; a corner joins two of them, with unit
joint-space directions u_in and u_out and turn du = u_out - u_in. Passed at path speed v, a
corner gets a blend of duration tau = 2 r + h centred on the time the polyline, traversed at v,
would reach it: every joint's velocity goes from v u_in to v u_out along one S-curve shape F
(``s_curve``: acceleration a ramp r at constant jerk, a hold h, a ramp r down to zero), the
same for all joints. Consecutive corners whose blends would overlap on the piece between them
turn as one (a ``Turns`` group, at one speed and one shape): the blends add up. At time t the
velocity is v (u_0 + sum_c du_c F(t - t_c)): the F(t - t_c) decrease along the group, so this is
a convex combination of the group's directions. So

- no joint exceeds what the velocity limits of the pieces allow;
- the acceleration is zero where a turn meets its pieces, so the motion is C2 there, and every
  joint's acceleration and jerk stay within v sum_c |du_c,i| / (r + h) and
  v sum_c |du_c,i| / (r (r + h)) (``turn_needs``);
- the motion leaves the polyline (traversed at v) by sum_c v du_c g(t - t_c) with
  0 <= g <= kappa = (r^2/6 + r h/4 + h^2/8) / (r + h) (``deviation_factor``), so no point of
  link k strays farther than v kappa sum_c sum_i |du_c,i| R_ik from the polyline's configuration
  at the same time (the displacement bound of ``kinematics``); outside the blends it is the
  polyline itself, and it ends on the turn's last piece.

Shortest shape for a speed v: with K_A = max_i sum_c |du_c,i| / A_i and K_J likewise with J_i,
the limits hold when r + h >= v K_A and r (r + h) >= v K_J: the S-curve of a change by v under
1 / K_A and 1 / K_J. A turn extends v tau / 2 along its first and last pieces.

How fast each corner is passed is chosen, and certified, in ``certified_blends``.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fibration_ros.core.s_curve import s_curve_shape

# unit directions closer than this count as one straight piece (velocity jump <= 1e-9 |q'|)
COLLINEAR = 1e-9
# a blend's samples keep at least this share of the clearance the path has near its corner (or
# the planner's safety margin, if that is more): how its speed is first guessed
CLEARANCE_SHARE = 0.1


@dataclass(frozen=True)
class Polyline:
    """A verified joint path as straight pieces: ``points`` are the path's points without
    repeats, piece k runs from ``corners[k]`` to ``corners[k + 1]`` (both indices into
    ``points``; the first and last are the path's ends) with unit direction ``directions[k]``
    and length ``lengths[k]`` (Euclidean, rad)."""

    points: np.ndarray
    corners: np.ndarray
    directions: np.ndarray
    lengths: np.ndarray
    arc: np.ndarray          # arc length of every point from the start

    @classmethod
    def of(cls, positions) -> "Polyline":
        points = np.asarray(positions, dtype=float)
        steps = np.linalg.norm(np.diff(points, axis=0), axis=1)
        points = points[np.concatenate([[True], steps > 1e-12])]   # repeated points carry no motion
        segments = np.diff(points, axis=0)
        lengths = np.linalg.norm(segments, axis=1)
        arc = np.concatenate([[0.0], np.cumsum(lengths)])
        if not len(segments):
            return cls(points, np.zeros(1, dtype=int), np.zeros((0, points.shape[1])), np.zeros(0), arc)
        units = segments / lengths[:, None]
        turn = np.linalg.norm(np.diff(units, axis=0), axis=1) > COLLINEAR
        corners = np.concatenate([[0], np.nonzero(turn)[0] + 1, [len(points) - 1]])
        spans = points[corners[1:]] - points[corners[:-1]]
        piece_lengths = arc[corners[1:]] - arc[corners[:-1]]
        return cls(points, corners, spans / piece_lengths[:, None], piece_lengths, arc)

    @property
    def pieces(self) -> int:
        return len(self.lengths)

    @property
    def inner_corners(self) -> int:
        """Corners where the path turns (its ends excluded)."""
        return max(0, self.pieces - 1)

    def turns(self) -> np.ndarray:
        """(C, n): u_out - u_in at each inner corner."""
        return np.diff(self.directions, axis=0)


@dataclass(frozen=True)
class BlendShape:
    """Per corner: the ramp ``r`` and hold ``h`` (s) of the common acceleration shape."""

    ramp: np.ndarray
    hold: np.ndarray

    @property
    def duration(self) -> np.ndarray:
        return 2 * self.ramp + self.hold

    def deviation_factor(self) -> np.ndarray:
        """kappa: a joint's largest distance from the polyline is v |du_i| kappa."""
        r, h = self.ramp, self.hold
        peak = r + h
        return np.where(peak > 0, (r * r / 6 + r * h / 4 + h * h / 8) / np.where(peak > 0, peak, 1.0), 0.0)


def blend_shape(speed, accel_need, jerk_need) -> BlendShape:
    """The shortest shape for corners passed at ``speed`` with K_A = ``accel_need`` and
    K_J = ``jerk_need``: the S-curve of a change by ``speed`` under 1 / K_A and 1 / K_J (a
    blend is one S-curve of the normalized velocity, scaled per joint by v du_i); zero where
    the speed is zero."""
    ramp, hold = s_curve_shape(speed, 1.0 / np.asarray(accel_need, dtype=float),
                               1.0 / np.asarray(jerk_need, dtype=float))
    return BlendShape(ramp, hold)


@dataclass(frozen=True)
class Turns:
    """Groups of consecutive inner corners passed as one: group g holds corners first[g] ..
    last[g] (inner corner c joins pieces c and c + 1); it enters along piece first[g] and leaves
    along piece last[g] + 1, and the pieces between are inside it."""

    first: np.ndarray
    last: np.ndarray

    @classmethod
    def singles(cls, corners: int) -> "Turns":
        return cls(np.arange(corners), np.arange(corners))

    def __len__(self) -> int:
        return len(self.first)

    def members(self) -> np.ndarray:
        """(C,) the turn each corner belongs to."""
        return np.repeat(np.arange(len(self)), self.last - self.first + 1)

    def open_pieces(self, pieces: int) -> np.ndarray:
        """The pieces outside every turn, in order: the stretches (len(self) + 1 of them)."""
        inside = np.zeros(pieces, dtype=bool)
        for first, last in zip(self.first, self.last):
            inside[first + 1:last + 1] = True
        return np.nonzero(~inside)[0]

    def magnitudes(self, polyline: "Polyline") -> np.ndarray:
        """(T, n): sum over each turn's corners of |du|."""
        return np.add.reduceat(np.abs(polyline.turns()), self.first, axis=0) if len(self) else \
            np.zeros((0, polyline.points.shape[1]))

    def merged(self, join: np.ndarray) -> "Turns":
        """Turns g and g + 1 as one where ``join[g]``."""
        starts = np.concatenate([[True], ~join])
        return Turns(self.first[starts], self.last[np.concatenate([~join, [True]])])


def turn_needs(magnitudes: np.ndarray, acceleration: np.ndarray, jerk: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(K_A, K_J) per turn from its summed turns ``magnitudes``: max_i |du_i| / A_i and / J_i."""
    return (magnitudes / acceleration).max(axis=1), (magnitudes / jerk).max(axis=1)


def blend_extent(speed, accel_need, jerk_need) -> np.ndarray:
    """How far (rad of arc) a blend at ``speed`` reaches along each of its pieces."""
    return 0.5 * np.asarray(speed, dtype=float) * blend_shape(speed, accel_need, jerk_need).duration


def turn_speed_tops(polyline: Polyline, turns: Turns, piece_tops: np.ndarray) -> np.ndarray:
    """(T,) the fastest each turn may be passed: the lowest path speed limit of the pieces it
    enters, crosses and leaves by (its velocity is a convex combination of theirs)."""
    return np.array([piece_tops[first:last + 2].min() for first, last in zip(turns.first, turns.last)])


def overlapping(polyline: Polyline, turns: Turns, speeds: np.ndarray, acceleration: np.ndarray,
                jerk: np.ndarray) -> np.ndarray:
    """(T - 1,) bool: turns g and g + 1, both passed (speed > 0) at ``speeds``, would overlap on
    the piece between them."""
    accel_need, jerk_need = turn_needs(turns.magnitudes(polyline), acceleration, jerk)
    extents = blend_extent(speeds, accel_need, jerk_need)
    between = polyline.lengths[turns.last[:-1] + 1]
    return (speeds[:-1] > 0) & (speeds[1:] > 0) & (extents[:-1] + extents[1:] > between)


def clearance_near(polyline: Polyline, turns: Turns, clearance_of, reach: np.ndarray, samples: int = 5) -> np.ndarray:
    """(T, n): per turn, each link's least clearance (``clearance_of``: configurations -> (M, n)
    clearances) at ``samples`` points of the polyline spread over each corner's neighbourhood
    of ``reach[g]`` of arc (what a blend's guessed speed keeps a share of; the motion is
    certified itself)."""
    corners = polyline.corners[1:-1]
    if not len(corners):
        return np.zeros((0, polyline.points.shape[1]))
    spread = np.linspace(-1.0, 1.0, samples)
    arcs = polyline.arc[corners][:, None] + reach[turns.members()][:, None] * spread
    arcs = np.clip(arcs, 0.0, polyline.arc[-1]).ravel()
    configurations = np.stack([np.interp(arcs, polyline.arc, polyline.points[:, j])
                               for j in range(polyline.points.shape[1])], axis=1)
    per_corner = clearance_of(configurations).reshape(len(corners), samples, -1).min(axis=1)
    return np.minimum.reduceat(per_corner, turns.first, axis=0)


def turn_slots(polyline: Polyline, first: int, last: int, speed: float, shape_ramp: float,
               shape_hold: float):
    """One turn at ``speed`` as constant-jerk slots: (durations (k,), joint jerks (k, n), start
    position and velocity (n,)). It starts on piece ``first`` v tau / 2 before the first corner;
    each corner's blend is centred on the time the polyline at ``speed`` reaches that corner,
    and the slots are the intervals between all the blends' phase boundaries."""
    ramp, hold = shape_ramp, shape_hold
    duration = 2 * ramp + hold
    corners = polyline.corners[first + 1:last + 2]
    centres = 0.5 * duration + (polyline.arc[corners] - polyline.arc[corners[0]]) / speed
    offsets = np.array([-0.5 * duration, -0.5 * duration + ramp, 0.5 * duration - ramp, 0.5 * duration])
    # the exact boundaries (a slot of a few ulps where two nearly meet integrates exactly; the
    # published points merge what falls in one nanosecond)
    bounds = np.unique((centres[:, None] + offsets).ravel())
    middles = 0.5 * (bounds[:-1] + bounds[1:])
    since = middles[:, None] - (centres - 0.5 * duration)[None, :]          # (slots, corners)
    rate = np.where((since > 0) & (since < ramp), 1.0, 0.0) - np.where(
        (since > ramp + hold) & (since < duration), 1.0, 0.0)
    # summed in order (not a BLAS product, whose rounding can depend on the arrays' alignment):
    # the same path gives the same motion in every process
    turned = (rate[:, :, None] * polyline.turns()[first:last + 1][None, :, :]).sum(axis=1)
    jerks = speed / (ramp * (ramp + hold)) * turned
    incoming = polyline.directions[first]
    start = polyline.points[corners[0]] - incoming * 0.5 * speed * duration
    return np.diff(bounds), jerks, start, speed * incoming
