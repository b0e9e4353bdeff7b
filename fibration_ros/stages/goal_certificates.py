"""Proofs for the tip-pose and joint-configuration goals (``Query.kind`` ``pose`` / ``joints``).

Every rule here claims infeasibility for the continuous problem; each argues its soundness in its
docstring. The rules the point goals have (``certificates``) serve these goals too, through two
reductions:

- a goal's *tip relaxation* (``Query.tip_relaxation``): a point goal whose goal set holds the
  query's, so a proof for it is a proof for the query;
- a pose goal's *wrist* (``wrist_problem``): the first n-1 links are an arm of their own whose
  tip is joint n; at any goal configuration joint n lies within the wrist tolerance of the wrist
  point, so every point rule applied to that smaller arm (stage 0's reach and goal region, the
  stage rule at stages 1..n-1, whose sets are those of the first n-1 links: R_mR depends on
  links 1..m only) proves the pose infeasible.

The rest: the last link at the pose (``pose_last_link_blocked``), and for a joint goal its
limits, its collision and its projection into each stage's start component.
"""
from __future__ import annotations

import math

import numpy as np
import shapely

from fibration_ros.core.geometry import TWO_PI
from fibration_ros.core.kinematics import joint_positions
from fibration_ros.core.result import Certificate, Reason
from fibration_ros.core.obstacle_union import disks_inside_one
from fibration_ros.core.scene import Arm, Query, Scene
from fibration_ros.stages.base_stage import BaseOccupancy
from fibration_ros.stages.certificates import MARGIN, _circumscribed_disk, capped_grown_union, goal_region_obstacles
from fibration_ros.stages.workspace import StageWorkspace

# points along a link at which a blocked-disk test is made (any one blocked point proves)
LINK_SAMPLES = 33


def wrist_tolerance(query: Query, last_length: float) -> float:
    """How far joint n can be from the wrist point at a goal configuration: the tip within t of
    the goal and the last link within a of theta put joint n = tip - l_n u(phi) within
    t + |l_n u(phi) - l_n u(theta)| = t + 2 l_n sin(|phi - theta| / 2) <= t + l_n min(a, 2) of
    goal - l_n u(theta) (2 sin(x / 2) <= min(x, 2)); plus rounding."""
    return (query.goal_tolerance + last_length * min(query.goal_orientation_tolerance, 2.0)) * (1 + 1e-12) + MARGIN


def wrist_problem(scene: Scene, query: Query) -> tuple[Scene, Query] | None:
    """(the first n-1 links among the same obstacles, the point query of their tip at the wrist
    ``goal - l_n (cos theta, sin theta)`` with ``wrist_tolerance``), or None for a 2R arm (one
    link is no arm of this package). A motion of the whole arm reaching the pose moves links
    1..n-1 without collision from the start's first n-1 angles to a configuration whose tip
    (joint n) lies within the wrist tolerance of the wrist: a proof for this problem holds for
    the pose."""
    arm = scene.arm
    if arm.n < 3 or query.kind != "pose":
        return None
    length = arm.link_lengths[-1]
    wrist = (query.goal[0] - length * math.cos(query.goal_theta), query.goal[1] - length * math.sin(query.goal_theta))
    proximal = Arm(arm.link_lengths[:-1], arm.joint_names[:-1], arm.link_radius, arm.joint_limits[:-1])
    # the wrist may lie beyond the coordinates' bound, its tolerance beyond the tolerances':
    # the covering query's disk holds it wherever the proximal arm reaches (a weaker goal)
    return (Scene(proximal, scene.obstacles),
            Query.covering(query.start[:-1], wrist, wrist_tolerance(query, length), proximal.total_length))


def as_wrist(certificate: Certificate | None, query: Query, wrist: Query) -> Certificate | None:
    """A point rule's certificate for the wrist, said as the pose's."""
    if certificate is None:
        return None
    certificate.evidence.update({"goal_kind": "pose", "applied_to": "wrist", "wrist": list(wrist.goal),
                                 "wrist_tolerance": wrist.goal_tolerance,
                                 "goal_orientation_tolerance": query.goal_orientation_tolerance})
    certificate.explanation = (f"the wrist (joint n, {wrist.goal[0]:.3f}, {wrist.goal[1]:.3f}, within "
                               f"{wrist.goal_tolerance:.3f} m) of the pose: " + certificate.explanation)
    return certificate


def _blocked_point(scene: Scene, reach: float, points: np.ndarray, radii: np.ndarray) -> int | None:
    """The first point whose closed disk (of its radius) lies inside the obstacles within
    ``reach`` of the base (``certificates.goal_region_obstacles``) grown by the link radius (less
    a margin), or None: inside one of them by signed distances (``disks_inside_one``, whatever
    their size), else inside an inner approximation of their union where it fits the overlay's
    cap (``certificates.capped_grown_union``, cached per obstacle set). Only points inside the
    union can have their disk inside it: one vectorized test picks them."""
    grow = max(0.0, scene.arm.link_radius - MARGIN)
    near, within = goal_region_obstacles(scene.obstacles, grow, reach, 0.0)
    if not near:
        return None
    inside_one = disks_inside_one(near, grow, points, radii)
    if inside_one.any():
        return int(np.argmax(inside_one))
    grown, _ = capped_grown_union(near, grow, within)
    if grown is None:
        return None
    inside = shapely.contains_xy(grown, points[:, 0], points[:, 1])
    for i in np.flatnonzero(inside):
        if grown.contains(_circumscribed_disk(points[i], float(radii[i]))):
            return int(i)
    return None


def pose_last_link_blocked(scene: Scene, query: Query) -> Certificate | None:
    """The last link can be free at no goal configuration of the pose.

    At a goal configuration the tip T lies within t of the goal G and the last link's angle phi
    within a of theta; the link's point at distance s from the tip is T - s u(phi), within
    |T - G| + s |u(phi) - u(theta)| <= t + s a of P_s = G - s u(theta) (the nominal link's point).
    So when the closed disk of radius t + s a about P_s lies inside the obstacles grown by the link
    radius (an inner approximation, compared through a circumscribed polygon), that point of the
    last link lies within the link radius of an obstacle at every goal configuration: each one
    collides (obstacles are closed), and no motion ends at the goal."""
    if query.kind != "pose" or not scene.obstacles:
        return None
    arm = scene.arm
    length = arm.link_lengths[-1]
    s = np.linspace(0.0, length, LINK_SAMPLES)
    direction = np.array([math.cos(query.goal_theta), math.sin(query.goal_theta)])
    points = np.asarray(query.goal) - s[:, None] * direction
    radii = (query.goal_tolerance + s * query.goal_orientation_tolerance) * (1 + 1e-12) + MARGIN
    hit = _blocked_point(scene, arm.total_length + query.goal_tolerance, points, radii)
    if hit is None:
        return None
    return Certificate(arm.n, Reason.GOAL_LAST_LINK_BLOCKED,
                       {"goal_kind": "pose", "point": points[hit].tolist(), "distance_from_tip": float(s[hit]),
                        "disk_radius": float(radii[hit]), "goal_tolerance": query.goal_tolerance,
                        "goal_orientation_tolerance": query.goal_orientation_tolerance,
                        "link_radius": arm.link_radius},
                       f"at the goal pose the last link's point {s[hit]:.3f} m from the tip lies inside an "
                       f"obstacle for every tip within {query.goal_tolerance:g} m and angle within "
                       f"{query.goal_orientation_tolerance:g} rad")


def joints_outside_limits(arm: Arm, query: Query) -> Certificate | None:
    """Some limited joint's tolerance interval [target - t, target + t] misses its limits: no
    configuration inside the limits is a goal configuration (a limited joint is never wrapped)."""
    if query.kind != "joints":
        return None
    target, tol = np.asarray(query.goal_joints), query.goal_joint_tolerance
    outside = [i for i in range(arm.n) if arm.limited[i]
               and (target[i] + tol < arm.lower[i] or target[i] - tol > arm.upper[i])]
    if not outside:
        return None
    detail = ", ".join(f"{arm.joint_names[i]} = {target[i]:.4f} +- {tol:g} not in [{arm.lower[i]:g}, {arm.upper[i]:g}]"
                       for i in outside)
    return Certificate(0, Reason.GOAL_OUTSIDE_LIMITS,
                       {"goal_kind": "joints", "joints": [arm.joint_names[i] for i in outside],
                        "goal_joint_tolerance": tol},
                       f"the goal configuration is outside the joint limits ({detail})")


def box_displacement_bounds(lengths, tolerance: float) -> np.ndarray:
    """(n,) b_k: the most any point of link k moves when every joint moves by at most t: joint i
    moves it by at most t times its distance to joint i, at most l_i + .. + l_k, so
    b_k = t sum_{i<=k} (l_i + .. + l_k) (the torus oracle's bound)."""
    lengths = np.asarray(lengths, dtype=float)
    bounds = [tolerance * sum(lengths[i:k + 1].sum() for i in range(k + 1)) for k in range(len(lengths))]
    return np.asarray(bounds) * (1 + 1e-12) + MARGIN


def joints_in_collision(scene: Scene, query: Query) -> Certificate | None:
    """Every configuration of the tolerance box collides: some point P of some link k at the goal
    configuration has its closed disk of radius b_k (``box_displacement_bounds``) inside the
    obstacles grown by the link radius (an inner approximation), so that link's point stays within
    the link radius of an obstacle throughout the box."""
    if query.kind != "joints" or not scene.obstacles:
        return None
    arm = scene.arm
    joints = joint_positions(arm.link_lengths, np.asarray(query.goal_joints))
    bounds = box_displacement_bounds(arm.link_lengths, query.goal_joint_tolerance)
    t = np.linspace(0.0, 1.0, LINK_SAMPLES)[None, :, None]
    # every link's points at once, link by link
    points = (joints[:-1, None] + t * (joints[1:, None] - joints[:-1, None])).reshape(-1, 2)
    hit = _blocked_point(scene, arm.total_length, points, np.repeat(bounds, LINK_SAMPLES))
    if hit is None:
        return None
    k = hit // LINK_SAMPLES
    return Certificate(0, Reason.GOAL_IN_COLLISION,
                       {"goal_kind": "joints", "link": k + 1, "point": points[hit].tolist(),
                        "disk_radius": float(bounds[k]), "goal_joint_tolerance": query.goal_joint_tolerance,
                        "link_radius": arm.link_radius},
                       f"the goal configuration collides (link {k + 1}) everywhere within "
                       f"{query.goal_joint_tolerance:g} rad of it")


def _axis_cells(centre: float, tolerance: float, origin: float, step: float, cells: int, wraps: bool) -> np.ndarray:
    """The cells of one base-grid axis whose closed cells meet [centre - t, centre + t] (widened by
    1e-9 rad); all of them when the interval wraps round."""
    low, high = centre - tolerance - 1e-9, centre + tolerance + 1e-9
    if wraps:
        if high - low >= TWO_PI - step:
            return np.arange(cells)
        first = math.floor((low - origin) / step)
        last = math.floor((high - origin) / step)
        return np.unique(np.arange(first, last + 1) % cells)
    first = max(0, math.floor((low - origin) / step))
    last = min(cells - 1, math.floor((high - origin) / step))
    return np.arange(first, last + 1)


def joints_base_component(occupancy: BaseOccupancy, start_cell: tuple[int, int], query: Query,
                          evidence: dict) -> Certificate | None:
    """Stage 2 (the 2R torus): no cell of the start's base component meets the goal's (q1, q2)
    box. A collision-free motion of the arm moves links 1-2 without collision, so its (q1, q2)
    stays in the start's component of the not-certainly-blocked cells (``base_stage``: a cell
    is blocked only when all of it collides, and a path from cell to cell passes through the
    closed cells around each crossing point, face-connected among themselves); its end lies in
    the box, so some closed cell of that component meets the box. The cells meeting the box are
    enumerated with a margin (closed cells: a box edge on a cell edge counts both)."""
    if query.kind != "joints":
        return None
    component = int(occupancy.components[start_cell])
    if component == 0:
        return None
    target, tol = query.goal_joints, query.goal_joint_tolerance
    axes = []
    for axis in range(2):
        cells = occupancy.shape[axis]
        centre = target[axis]
        if not occupancy.wraps[axis] and occupancy.limits[axis] is None:
            return None
        axes.append(_axis_cells(centre, tol, occupancy.origins[axis], occupancy.step, cells, occupancy.wraps[axis]))
    if not all(len(a) for a in axes):
        return None   # outside the grid: the limits rule speaks for that
    box = occupancy.components[np.ix_(axes[0], axes[1])]
    if (box == component).any():
        return None
    others = sorted(int(c) for c in np.unique(box) if c)
    return Certificate(2, Reason.GOAL_IN_OTHER_COMPONENT,
                       {"goal_kind": "joints", "goal_joint_tolerance": tol, "start_component": component,
                        "goal_components": others, "goal_cells": int(box.size), **evidence},
                       "stage 2: the goal's (q1, q2) lies "
                       + (f"in another component of the 2R torus than the start's ({len(others)} other)"
                          if others else "only in cells where links 1-2 certainly collide"))


def joints_fiber_component(arm: Arm, query: Query, stage: StageWorkspace, evidence: dict) -> Certificate | None:
    """Stage m >= 3: no (pivot cell, orientation bin) pair of the start's component in
    R_(m-1)R x S^1 (``StageWorkspace.fiber_component``) meets the goal box's projection.

    At a configuration of the box, joint m (link m's pivot) lies within
    D = t sum_{j<m} (l_j + .. + l_(m-1)) of its position P at the goal configuration, and link m's
    absolute angle q_1 + .. + q_m within m t of the goal's. A collision-free motion of the arm
    moves links 1..m without collision, so by ``fiber_lift``'s invariant every closed pair around
    its (pivot, angle) stays in the start's component, its end's among them; that end lies in the
    square of half-width D about P and the angle interval, so some pair of the component meets
    them. The pairs meeting them are enumerated with a margin."""
    if query.kind != "joints" or not stage.certifiable or not stage.has_fiber_component:
        return None
    m = stage.stage
    lengths = np.asarray(arm.link_lengths, dtype=float)
    target, tol = np.asarray(query.goal_joints), query.goal_joint_tolerance
    pivot = joint_positions(lengths, target)[m - 1]
    reach = (tol * sum(lengths[j:m - 1].sum() for j in range(m - 1))) * (1 + 1e-12) + MARGIN
    lattice = stage.lattice
    slack = MARGIN + 1e-9 * lattice.cell
    first = np.clip(lattice.index(pivot - reach - slack), 0, lattice.size)
    last = np.clip(lattice.index(pivot + reach + slack) + 1, 0, lattice.size)
    if not (first < last).all():
        return None   # the pivot off the lattice: only rounding could put it there
    bins = stage.fiber_samples
    step = TWO_PI / bins
    angle = float(target[:m].sum())
    spread = m * tol * (1 + 1e-12) + 1e-9
    if 2 * spread >= TWO_PI - step:
        wanted = np.arange(bins)
    else:
        low = math.floor((angle - spread + math.pi) / step)
        high = math.floor((angle + spread + math.pi) / step)
        wanted = np.unique(np.arange(low, high + 1) % bins)
    window = stage.fiber_component_window(slice(first[0], last[0]), slice(first[1], last[1]))
    if window[:, :, wanted].any():
        return None
    return Certificate(m, Reason.GOAL_IN_OTHER_COMPONENT,
                       {"goal_kind": "joints", "goal_joint_tolerance": tol, "pivot": pivot.tolist(),
                        "pivot_uncertainty": reach, "orientation": angle, "orientation_uncertainty": spread,
                        "stage_cells": stage.cell_count, **evidence},
                       f"stage {m}: the goal configuration's (joint {m} position, link {m} angle) lies outside "
                       f"the start's component of R_{m - 1}R x S^1")
