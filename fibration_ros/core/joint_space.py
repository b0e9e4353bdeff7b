"""The configuration space the answer side searches: continuous joints are circles, limited
joints are intervals.

One place decides what "the motion from a to b" means: a continuous joint turns the short way
round (its difference is wrapped), a limited joint moves by the plain difference and is never
wrapped, so a straight motion between two points inside the limit box stays inside (the box is
convex). Every search, repair, goal configuration and shortcut goes through ``delta``.
"""
from __future__ import annotations

import math

import numpy as np

from fibration_ros.core.geometry import TWO_PI
from fibration_ros.core.scene import Arm


def joint_delta(a, b, limited: np.ndarray | None = None) -> np.ndarray:
    """b - a per joint (broadcast): wrapped into [-pi, pi) on continuous joints, the plain
    difference where ``limited`` (None: every joint continuous)."""
    difference = np.asarray(b, dtype=float) - np.asarray(a, dtype=float)
    wrapped = (difference + math.pi) % TWO_PI - math.pi
    return wrapped if limited is None else np.where(limited, difference, wrapped)


class JointSpace:
    """The joint space of one arm: ``delta`` is the one meaning of "the straight motion from a
    to b"; samples, clipping and ``into_limits`` keep points inside the limit box."""

    def __init__(self, arm: Arm):
        self.n = arm.n
        self.limited = arm.limited
        self.lower = arm.lower
        self.upper = arm.upper
        self.any_limited = bool(self.limited.any())
        # the sampling box: the limits, or one turn of a continuous joint
        self.box_lower = np.where(self.limited, self.lower, -math.pi)
        self.box_upper = np.where(self.limited, self.upper, math.pi)

    def delta(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """The straight motion's joint change from a to b (broadcast): wrapped only where continuous."""
        return joint_delta(a, b, self.limited if self.any_limited else None)

    def toward(self, reference: np.ndarray, q: np.ndarray) -> np.ndarray:
        """q's copy reached from ``reference`` by ``delta`` (the nearest copy on continuous joints)."""
        return reference + self.delta(reference, q)

    def inside(self, q: np.ndarray) -> np.ndarray:
        """(...,) bool: inside the limits on every limited joint."""
        if not self.any_limited:
            return np.ones(np.shape(q)[:-1], dtype=bool)
        return ((q >= self.lower) & (q <= self.upper)).all(axis=-1)

    def into_limits(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The same arm poses with each limited angle shifted by whole turns into its limits
        where one such copy exists (an angle and its 2 pi copies are one pose); (q, inside)."""
        q = np.array(q, dtype=float)
        if not self.any_limited:
            return q, np.ones(q.shape[:-1], dtype=bool)
        turns = np.ceil((self.lower - q) / TWO_PI)
        shifted = np.where(self.limited, q + turns * TWO_PI, q)
        return shifted, self.inside(shifted)

    def sample(self, rng: np.random.Generator, count: int) -> np.ndarray:
        return rng.uniform(self.box_lower, self.box_upper, (count, self.n))

    def clip(self, q: np.ndarray) -> np.ndarray:
        return np.clip(q, self.lower, self.upper) if self.any_limited else np.asarray(q, dtype=float)
