"""Time parameterisation of a verified polyline: a jerk-limited motion, C2 and piecewise cubic in
time, that follows the polyline along its straight stretches and turns its corners along blends
(``blending``), or stops at a corner whose speed is zero.

Along a straight stretch of piece k the motion is q(t) = c_k + u_k s(t) exactly: it never leaves
the piece's line, and s never decreases. Joint i moves at u_ki s', so the path limits
V_k = min_i V_i / |u_ki| (likewise A_k, J_k) keep every joint within its own. s(t) is a double-S
profile between the speeds of the blends at the stretch's ends (acceleration zero there): an
S-curve up to a peak speed, a cruise, an S-curve down, the peak as high as the stretch allows
(time-optimal for these end states, as ruckig's solution is: ``test_time_parameterization``
compares them). Each S-curve is a trapezoid (or triangle) of acceleration at constant jerk.

No phase is shorter than ``MIN_PHASE`` (1 ms) unless the stretch is a cruise too short to do
anything else: so published points lie 1 ms apart at least, and the float rounding of their
positions (1e-15 rad) perturbs what a controller's cubic or quintic interpolation derives from
them by less than 3e-5 rad/s^3 of jerk. A shape that would need a shorter phase takes a longer,
gentler one. Without a jerk limit the jerk is A_i / MIN_PHASE: every acceleration ramps to its
limit within 1 ms, a step as far as a 1 kHz controller can tell.

Corner speeds: the corners are grouped into turns (neighbours whose blends at their caps would
overlap turn as one, at their lowest cap); each turn's speed is at most its cap and what its
pieces' velocity limits allow, lowered so that neighbouring turns share the stretch between them
in proportion to what their blends want of it, then by one backward and one forward pass so that
every stretch, between the blends' largest extents, is long enough to change speed from one
turn's to the next (the speed-change distance is increasing in the target speed, so each pass
takes the largest admissible speed). A group that would be passed at speed zero is split into
stops. Limits are used shrunk by ``LIMIT_SHRINK`` so the published values' rounding never lets
a derivative pass them.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from fibration_ros.core import blending
from fibration_ros.core.blending import Polyline, Turns
from fibration_ros.core.s_curve import MIN_PHASE, s_curve_shape, speed_change_distance
from fibration_ros.core.scene import SceneError

# rad/s^2 when the caller gives no acceleration limit (the node's max_joint_acceleration default)
DEFAULT_MAX_JOINT_ACCELERATION = 2.0
# the motion is planned within limits this much tighter than the given ones
LIMIT_SHRINK = 1.0 - 1e-4


@dataclass(frozen=True)
class JointLimits:
    """Per-joint limits: velocity (rad/s, may be inf), acceleration (rad/s^2) and jerk (rad/s^3;
    None: no jerk limit, so the acceleration-limited motion with 1 ms ramps)."""

    velocity: np.ndarray
    acceleration: np.ndarray
    jerk: np.ndarray | None = None

    def planned(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(V, A, J) the motion is planned within: shrunk, J at most A / MIN_PHASE."""
        acceleration = LIMIT_SHRINK * self.acceleration
        jerk = acceleration / MIN_PHASE if self.jerk is None else \
            np.minimum(LIMIT_SHRINK * self.jerk, acceleration / MIN_PHASE)
        return LIMIT_SHRINK * self.velocity, acceleration, jerk


def _per_joint(value, n: int, what: str, allow_inf: bool) -> np.ndarray:
    limits = np.asarray(value, dtype=float)
    limits = np.broadcast_to(limits, (n,)).copy() if limits.ndim == 0 else limits
    if limits.shape != (n,):
        raise SceneError(f"{what} must be a number or one value per joint ({n}), got {limits.size} values")
    if not (np.all(limits > 0) and (allow_inf or np.all(np.isfinite(limits)))):
        raise SceneError(f"{what} must be positive{'' if allow_inf else ' and finite'}, got {limits.tolist()}")
    return limits


def joint_limits(n: int, max_velocity, max_acceleration=None, max_jerk=None) -> JointLimits:
    """Validated limits, each a scalar or one value per joint (SceneError otherwise);
    ``max_acceleration`` None: DEFAULT_MAX_JOINT_ACCELERATION; ``max_jerk`` None: no jerk limit."""
    acceleration = DEFAULT_MAX_JOINT_ACCELERATION if max_acceleration is None else max_acceleration
    return JointLimits(_per_joint(max_velocity, n, "max_joint_velocity", allow_inf=True),
                       _per_joint(acceleration, n, "max_joint_acceleration", allow_inf=False),
                       None if max_jerk is None else _per_joint(max_jerk, n, "max_joint_jerk", allow_inf=False))


# ---- corner speeds ----------------------------------------------------------------------
def largest_admissible(low, high, admissible, rounds: int = 3, count: int = 128) -> np.ndarray:
    """Per row, the largest value in [low, high] that ``admissible`` accepts, to 1 / count^rounds
    of the interval, on the admissible side: ``admissible(candidates)`` takes (rows, count + 1)
    values and returns which it accepts, all accepted ones below all refused ones (a monotone
    test), ``low`` always accepted."""
    low, high = np.atleast_1d(np.asarray(low, dtype=float)).copy(), np.atleast_1d(np.asarray(high, dtype=float)).copy()
    rows = np.arange(len(low))
    for _ in range(rounds):
        candidates = low[:, None] + (high - low)[:, None] * np.linspace(0.0, 1.0, count + 1)
        fits = admissible(candidates)
        fits[:, 0] = True
        best = fits.sum(axis=1) - 1            # the accepted ones come first
        top = best == count
        low = candidates[rows, best]
        high = np.where(top, high, candidates[rows, np.minimum(best + 1, count)])
    return low


def _reachable_speed(speed: float, distance: float, accel: float, jerk: float, top: float) -> float:
    """The largest speed in [speed, top] (``top`` when that is lower) an S-curve from ``speed``
    reaches within ``distance``."""
    if top <= speed:
        return top
    # an S-curve to v lasts 2 MIN_PHASE at least at a mean speed above v / 2: it needs more than
    # v MIN_PHASE of arc, so the search need not look above distance / MIN_PHASE
    high = min(top, max(speed, distance / MIN_PHASE))
    return float(largest_admissible(speed, high,
                                    lambda v: speed_change_distance(speed, v, accel, jerk) <= distance)[0])


def corner_speeds(caps: np.ndarray, room: np.ndarray, accel: np.ndarray, jerk: np.ndarray) -> np.ndarray:
    """Speeds at every corner, ends included (zero there): at most ``caps`` (inner corners), and
    such that stretch k (``room[k]`` of arc between the blends) can change speed from corner k's
    to corner k+1's. One backward pass lowers a corner that could not brake in time, one forward
    pass a corner it could not reach: R(v, x) >= v, so the forward pass keeps what the backward
    one ensured (the TOPP argument)."""
    speeds = np.concatenate([[0.0], caps, [0.0]])
    last = len(speeds) - 1
    for k in range(last - 1, 0, -1):
        speeds[k] = _reachable_speed(speeds[k + 1], room[k], accel[k], jerk[k], speeds[k])
    for k in range(1, last):
        speeds[k] = _reachable_speed(speeds[k - 1], room[k - 1], accel[k - 1], jerk[k - 1], speeds[k])
    return speeds


def path_limits(polyline: Polyline, velocity, accel, jerk) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(V_k, A_k, J_k) per piece: the path limits that keep every joint within its own. An
    infinite velocity limit becomes the speed no motion along the path can reach from rest."""
    magnitude = np.abs(polyline.directions)
    safe = np.where(magnitude > 0, magnitude, 1.0)

    def along(limit):
        return np.where(magnitude > 0, limit / safe, np.inf).min(axis=1)

    path_accel, path_jerk = along(accel), along(jerk)
    top = math.sqrt(2.0 * float(path_accel.max(initial=0.0)) * float(polyline.lengths.sum()))
    return np.minimum(along(velocity), top), path_accel, path_jerk


@dataclass(frozen=True)
class Motion:
    """A piecewise-cubic motion: segment k starts in the state (``positions[k]``,
    ``velocities[k]``, ``accelerations[k]``) and moves with constant jerk ``jerks[k]`` for
    ``durations[k]`` s; ``corners[k]``: the inner corners (two indices, -1 for none) whose speeds
    shaped it; ``end``: where it ends, at rest (the path's last point); ``corner_speeds``."""

    durations: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray
    accelerations: np.ndarray
    jerks: np.ndarray
    corners: np.ndarray
    end: np.ndarray
    corner_speeds: np.ndarray   # (C,) the path speed each inner corner is passed at (0: a stop)

    @property
    def starts(self) -> np.ndarray:
        return np.concatenate([[0.0], np.cumsum(self.durations)[:-1]])

    @property
    def duration(self) -> float:
        return float(self.durations.sum())

    def state_at(self, times, segments=None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(positions, velocities, accelerations) at ``times``, each from the segment it falls in
        or from ``segments`` (extrapolated the little it may lie outside)."""
        times = np.asarray(times, dtype=float)
        starts = self.starts
        k = np.clip(np.searchsorted(starts, times, side="right") - 1, 0, len(starts) - 1) if segments is None \
            else np.asarray(segments)
        tau = (times - starts[k])[:, None]
        p, v, a, j = self.positions[k], self.velocities[k], self.accelerations[k], self.jerks[k]
        return (p + tau * (v + tau * (a / 2 + tau * j / 6)), v + tau * (a + tau * j / 2), a + tau * j)

    def segment_ends(self) -> np.ndarray:
        tau = self.durations[:, None]
        return self.positions + tau * (self.velocities + tau * (self.accelerations / 2 + tau * self.jerks / 6))


def integrate(durations: np.ndarray, jerks: np.ndarray, position, velocity, acceleration):
    """Start states (each (..., slots, d)) of consecutive constant-jerk slots from a first state."""
    starts = []
    for slot in range(durations.shape[1]):
        starts.append((position, velocity, acceleration))
        t = durations[:, slot, None]
        j = jerks[:, slot]
        position = position + t * (velocity + t * (acceleration / 2 + t * j / 6))
        velocity = velocity + t * (acceleration + t * j / 2)
        acceleration = acceleration + t * j
    return tuple(np.stack(values, axis=1) for values in zip(*starts))


def _peak_speeds(room, v0, v1, top, accel, jerk) -> np.ndarray:
    """Per stretch, the highest peak speed in [max(v0, v1), top] whose two S-curves fit ``room``."""
    columns = [x[:, None] for x in (v0, v1, accel, jerk, room)]

    def fits(peak):
        first, last, a, j, length = columns
        return (speed_change_distance(first, peak, a, j) + speed_change_distance(peak, last, a, j)) <= length

    low = np.maximum(v0, v1)
    # a peak above both ends needs an S-curve: more than peak MIN_PHASE of arc (as in
    # _reachable_speed), so the search looks no higher than room / MIN_PHASE
    return largest_admissible(low, np.maximum(np.minimum(top, room / MIN_PHASE), low), fits)


def stretch_slots(room, v0, v1, top, accel, jerk) -> tuple[np.ndarray, np.ndarray]:
    """(durations, path jerks), each (stretches, 7): S-curve up (ramp, hold, ramp), cruise,
    S-curve down, covering exactly ``room`` of arc from speed ``v0`` to ``v1``. A cruise shorter
    than MIN_PHASE is absorbed by an S-curve made that much gentler (a longer hold, or longer
    ramps); only a stretch with no S-curve at all keeps it."""
    peak = _peak_speeds(room, v0, v1, top, accel, jerk)
    up_ramp, up_hold = s_curve_shape(peak - v0, accel, jerk)
    down_ramp, down_hold = s_curve_shape(peak - v1, accel, jerk)
    covered = (0.5 * (v0 + peak) * (2 * up_ramp + up_hold) + 0.5 * (peak + v1) * (2 * down_ramp + down_hold))
    cruise = np.maximum(room - covered, 0.0)
    short = (cruise > 0) & (cruise < MIN_PHASE * peak)
    into_up = short & (peak > v0)
    into_down = short & ~into_up & (peak > v1)
    up_mean, down_mean = np.maximum(0.5 * (v0 + peak), 1e-300), np.maximum(0.5 * (peak + v1), 1e-300)
    up_hold, up_ramp = _gentler(up_ramp, up_hold, np.where(into_up, cruise / up_mean, 0.0))
    down_hold, down_ramp = _gentler(down_ramp, down_hold, np.where(into_down, cruise / down_mean, 0.0))
    if np.any((cruise > 0) & (peak <= 0)):
        raise ValueError("a stretch with room to cover but no speed to cover it at")
    cruise_time = np.where(into_up | into_down, 0.0, cruise / np.where(peak > 0, peak, 1.0))
    up_jerk = np.where(up_ramp > 0, (peak - v0) / np.where(up_ramp > 0, up_ramp * (up_ramp + up_hold), 1.0), 0.0)
    down_jerk = np.where(down_ramp > 0, (peak - v1) / np.where(down_ramp > 0, down_ramp * (down_ramp + down_hold), 1.0),
                         0.0)
    durations = np.stack([up_ramp, up_hold, up_ramp, cruise_time, down_ramp, down_hold, down_ramp], axis=1)
    zero = np.zeros_like(up_jerk)
    jerks = np.stack([up_jerk, zero, -up_jerk, zero, -down_jerk, zero, down_jerk], axis=1)
    return durations, jerks


def _gentler(ramp, hold, extra):
    """An S-curve lasting ``extra`` longer at the same change of speed: a longer hold for a
    trapezoid, longer ramps for a triangle (lower acceleration and jerk either way)."""
    trapezoid = hold > 0
    return np.where(trapezoid, hold + extra, hold), np.where(trapezoid, ramp, ramp + extra / 2)


def time_parameterize(polyline: Polyline, limits: JointLimits, caps: np.ndarray | None = None) -> Motion:
    """The motion along ``polyline`` with each inner corner passed at most at its cap (None or
    0: the arm stops there), within ``limits`` (module docstring)."""
    velocity, accel, jerk = limits.planned()
    n = polyline.points.shape[1]
    if not polyline.pieces:
        nothing = np.zeros((0, n))
        return Motion(np.zeros(0), nothing, nothing, nothing, nothing, np.zeros((0, 2), dtype=int),
                      polyline.points[-1].copy(), np.zeros(0))
    piece_tops, path_accel, path_jerk = path_limits(polyline, velocity, accel, jerk)
    caps = np.zeros(polyline.inner_corners) if caps is None else np.asarray(caps, dtype=float)
    turns = turns_at(polyline, caps, piece_tops, accel, jerk)
    while True:
        plan = _TurnPlan(polyline, turns, caps, piece_tops, path_accel, path_jerk, accel, jerk)
        # a group of corners passed at speed 0 would stop at none of them: split it
        stalled = (plan.speeds[1:-1] <= 0) & (turns.last > turns.first)
        if not stalled.any():
            break
        turns = _split(turns, stalled)
    return plan.motion()


def turns_at(polyline: Polyline, caps, piece_tops, accel, jerk) -> Turns:
    """The corners grouped into turns: neighbours whose blends at their caps would overlap join,
    until none do (a group's cap is its corners' lowest, its blends its corners' sum)."""
    turns = Turns.singles(polyline.inner_corners)
    while len(turns) > 1:
        speeds = np.minimum(np.minimum.reduceat(caps, turns.first),
                            blending.turn_speed_tops(polyline, turns, piece_tops))
        join = blending.overlapping(polyline, turns, speeds, accel, jerk)
        if not join.any():
            break
        # join one of each run of overlaps at a time, so a merged group is measured again
        join &= ~np.concatenate([[False], join[:-1]])
        turns = turns.merged(join)
    return turns


def _split(turns: Turns, which: np.ndarray) -> Turns:
    first, last = [], []
    for g, (a, b) in enumerate(zip(turns.first, turns.last)):
        corners = range(a, b + 1) if which[g] else [a]
        first += list(corners)
        last += list(corners) if which[g] else [b]
    return Turns(np.array(first, dtype=int), np.array(last, dtype=int))


class _TurnPlan:
    """The speeds, extents and stretches of one grouping of the corners into turns."""

    def __init__(self, polyline: Polyline, turns: Turns, caps, piece_tops, path_accel, path_jerk, accel, jerk):
        self.polyline, self.turns = polyline, turns
        self.accel_need, self.jerk_need = blending.turn_needs(turns.magnitudes(polyline), accel, jerk)
        stretches = turns.open_pieces(polyline.pieces)
        self.stretches = stretches
        self.lengths = polyline.lengths[stretches]
        self.top, self.accel, self.jerk = piece_tops[stretches], path_accel[stretches], path_jerk[stretches]
        caps = np.minimum(np.minimum.reduceat(caps, turns.first) if len(turns) else np.zeros(0),
                          blending.turn_speed_tops(polyline, turns, piece_tops) if len(turns) else np.zeros(0))
        caps = self._within_reach(caps)
        widest = np.concatenate([[0.0], self.extent(caps), [0.0]])
        # room for each stretch between its turns at their caps; a hair less, so rounding never
        # leaves a stretch short of the distance its change of speed needs
        room = np.maximum(self.lengths - widest[:-1] - widest[1:], 0.0) * (1 - 1e-12)
        self.speeds = corner_speeds(caps, room, self.accel, self.jerk)
        extents = np.concatenate([[0.0], self.extent(self.speeds[1:-1]), [0.0]])
        self.extents = _swallow_short_cruises(extents, self.speeds, self.lengths, self.accel, self.jerk)

    def extent(self, speeds) -> np.ndarray:
        return blending.blend_extent(speeds, self.accel_need, self.jerk_need)

    def _within_reach(self, caps) -> np.ndarray:
        """Caps lowered so that neighbouring turns share a stretch in proportion to what they
        want of it, the first and last stretch keeping what starting and stopping need."""
        if not len(caps):
            return caps
        stops = (float(speed_change_distance(0.0, caps[0], self.accel[0], self.jerk[0])),
                 float(speed_change_distance(caps[-1], 0.0, self.accel[-1], self.jerk[-1])))
        reach = blend_reach(self.lengths, self.extent(caps), stops)
        # a blend at v lasts 2 MIN_PHASE at least, so it reaches more than v MIN_PHASE
        return largest_admissible(np.zeros_like(caps), np.minimum(caps, reach / MIN_PHASE),
                                  lambda v: blending.blend_extent(v, self.accel_need[:, None],
                                                                  self.jerk_need[:, None]) <= reach[:, None])

    def motion(self) -> Motion:
        polyline, extents = self.polyline, self.extents
        durations, path_jerks = stretch_slots(self.lengths - extents[:-1] - extents[1:], self.speeds[:-1],
                                              self.speeds[1:], self.top, self.accel, self.jerk)
        s, s_speed, s_accel = integrate(durations, path_jerks[..., None], extents[:-1, None],
                                         self.speeds[:-1, None], np.zeros((len(self.lengths), 1)))
        u = polyline.directions[self.stretches][:, None, :]
        origin = polyline.points[polyline.corners[self.stretches]][:, None, :]
        stretches = [(durations[i], origin[i] + u[i] * s[i], u[i] * s_speed[i], u[i] * s_accel[i],
                      u[i] * path_jerks[i][:, None]) for i in range(len(self.lengths))]
        turns = [self._turn(g) for g in range(len(self.turns))]
        before = np.concatenate([[-1], self.turns.last])
        after = np.concatenate([self.turns.first, [-1]])
        blocks, tags = [], []
        for i, stretch in enumerate(stretches):
            blocks.append(stretch)
            tags.append((before[i], after[i]))
            if i < len(turns):
                blocks.append(turns[i])
                tags.append((self.turns.first[i], self.turns.last[i]))
        speeds = np.repeat(self.speeds[1:-1], self.turns.last - self.turns.first + 1)
        return _assemble(blocks, tags, polyline.points[-1], speeds)

    def _turn(self, g: int):
        """Turn g's slots, its shape made gentler where its extent was grown."""
        speed = float(self.speeds[g + 1])
        n = self.polyline.points.shape[1]
        if speed <= 0:
            nothing = np.zeros((0, n))
            return np.zeros(0), nothing, nothing, nothing, nothing
        shape = blending.blend_shape(speed, self.accel_need[g], self.jerk_need[g])
        longer = max(0.0, 2 * float(self.extents[g + 1]) / speed - float(shape.duration))
        hold, ramp = _gentler(shape.ramp, shape.hold, longer)
        first, last = int(self.turns.first[g]), int(self.turns.last[g])
        durations, jerks, position, velocity = blending.turn_slots(self.polyline, first, last, speed,
                                                                   float(ramp), float(hold))
        p, v, a = integrate(durations[None], jerks[None], position[None], velocity[None], np.zeros((1, n)))
        return durations, p[0], v[0], a[0], jerks


def _assemble(blocks, tags, end, speeds) -> Motion:
    """The blocks (stretch 0, turn 0, stretch 1, ...) in time order, without slots of zero
    duration; every slot tagged with the corners (first, last) whose speeds shaped it."""
    parts = [np.concatenate([block[i] for block in blocks]) for i in range(5)]
    corners = np.concatenate([np.tile(tag, (len(block[0]), 1)) for block, tag in zip(blocks, tags)])
    keep = parts[0] > 0
    return Motion(*(part[keep] for part in parts), corners[keep], end.copy(), speeds)


def blend_reach(lengths: np.ndarray, wanted: np.ndarray, stops: tuple[float, float] = (0.0, 0.0)) -> np.ndarray:
    """(T,) how far each turn may reach along its stretches: a stretch whose two turns want more
    than its length (``wanted``: their extents at their caps; ``stops``: what the first and last
    stretch need to start and to stop) shares it in proportion."""
    ends = np.concatenate([[stops[0]], wanted, [stops[1]]])
    demand = ends[:-1] + ends[1:]
    share = np.minimum(1.0, lengths / np.where(demand > 0, demand, 1.0))
    return wanted * np.minimum(share[:-1], share[1:])


def _swallow_short_cruises(extents, speeds, lengths, accel, jerk) -> np.ndarray:
    """Turn extents (ends included at 0) grown into the stretches that would be a cruise shorter
    than MIN_PHASE between two turns passed at one speed (a published interval too short for its
    positions' rounding): each turn takes half, gentler at the same speed, where the stretch on
    its other side keeps what its change of speed needs plus MIN_PHASE of cruise."""
    extents = extents.copy()
    for k in range(1, len(lengths) - 1):
        v = speeds[k]
        gap = lengths[k] - extents[k] - extents[k + 1]
        if not (v > 0 and speeds[k + 1] == v and 0 < gap < MIN_PHASE * v):
            continue
        sides = ((k - 1, speeds[k - 1], v), (k + 1, v, speeds[k + 2]))
        room = [lengths[i] - extents[i] - extents[i + 1] - gap / 2
                - float(speed_change_distance(a, b, accel[i], jerk[i])) - MIN_PHASE * max(a, b) for i, a, b in sides]
        if min(room) >= 0:
            extents[k] += gap / 2
            extents[k + 1] += gap / 2
    return extents


# rad: no joint moves farther between two published points (well inside the pi beyond which a
# reader of the points could not tell which way an unwrapped joint turned)
MAX_POINT_STEP = 1.0


@dataclass(frozen=True)
class PublishedPoints:
    """What a JointTrajectory carries: times (s, whole nanoseconds, as the message stores them),
    and positions, velocities and accelerations there, from the motion at those times;
    ``segments``: for each interval between points, the motion's segment it lies in."""

    times: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray
    accelerations: np.ndarray
    segments: np.ndarray


def published_points(motion: Motion, lower=None, upper=None, splits=None) -> PublishedPoints:
    """A point at every boundary of the motion's segments (and between them where a joint would
    move more than MAX_POINT_STEP), at the motion's state there: between consecutive points the
    motion is one cubic, so a controller's cubic (positions and velocities) and quintic (and
    accelerations) interpolation both reproduce it, up to the rounding of the published values.
    The first point is the path's start, the last its end at rest; positions are clipped into
    [lower, upper] (rounding only: the motion stays in the limit box). ``splits``: per segment,
    into how many equal intervals at least."""
    if not len(motion.durations):
        still = motion.end[None, :]
        return PublishedPoints(np.zeros(1), still.copy(), np.zeros_like(still), np.zeros_like(still),
                               np.zeros(0, dtype=int))
    # a bound on how far a joint moves in a segment's time: |v0| + |a0| h + |j| h^2 / 2 times h
    h = motion.durations[:, None]
    reach = ((np.abs(motion.velocities) + h * (np.abs(motion.accelerations) + h * np.abs(motion.jerks) / 2)) * h)
    splits = np.maximum(np.ceil(reach.max(axis=1) / MAX_POINT_STEP).astype(int), 1 if splits is None else splits)
    segment = np.repeat(np.arange(len(splits)), splits)
    within = np.arange(len(segment)) - np.repeat(np.cumsum(splits) - splits, splits)
    times = np.append(motion.starts[segment] + motion.durations[segment] * within / splits[segment], motion.duration)
    # whole nanoseconds, as time_from_start holds them: a boundary's state comes from the longer
    # of its two segments (extrapolated the rounding), so the longer interval keeps the motion
    # exactly and the shorter one takes the rounding; boundaries closer than 1 ns are one point
    earlier = (within == 0) & (segment > 0)
    earlier[earlier] = motion.durations[segment[earlier] - 1] > motion.durations[segment[earlier]]
    # a boundary at rest (a stop at a corner) is published exactly: there, nothing moves
    resting = np.append((within == 0) & ~motion.velocities[segment].any(axis=1)
                        & ~motion.accelerations[segment].any(axis=1), True)
    exact = np.append(segment, len(splits) - 1)
    segment = np.append(np.where(earlier, segment - 1, segment), len(splits) - 1)
    nanoseconds = np.round(times * 1e9).astype(np.int64)
    last = np.append(nanoseconds[1:] != nanoseconds[:-1], True)
    nanoseconds, segment, resting, exact = nanoseconds[last], segment[last], resting[last], exact[last]
    times = nanoseconds / 1e9
    positions, velocities, accelerations = motion.state_at(times, segment)
    positions[resting], velocities[resting], accelerations[resting] = motion.positions[exact[resting]], 0.0, 0.0
    positions[0] = motion.positions[0]
    positions[-1], velocities[-1], accelerations[-1] = motion.end, 0.0, 0.0
    if lower is not None:
        positions = np.clip(positions, lower, upper)
    middles = 0.5 * (times[:-1] + times[1:])
    segments = np.clip(np.searchsorted(motion.starts, middles, side="right") - 1, 0, len(motion.durations) - 1)
    return PublishedPoints(times, positions, velocities, accelerations, segments)
