"""Rules that prove a query infeasible for the continuous problem.

Each rule rests only on sets that contain everything the arm can truly reach, and compares with a
small margin in the safe direction. Stage 0 rules need no stage workspace; the stage rule applies
to any R_mR: the tip is at most sum_{k>m} l_k from the tip of link m (the paper's literal
"x_g not in R_mR" is only right for m = n).
"""
from __future__ import annotations

import functools
import math

import numpy as np
from shapely.geometry import Point, Polygon

from fibration_ros.core.result import Certificate, Reason
from fibration_ros.core.obstacle_union import base_distance_bound, obstacle_union
from fibration_ros.core.scene import Circle, Query, Scene
from fibration_ros.stages.workspace import StageWorkspace

MARGIN = 1e-9
_DISK_VERTICES = 64


def _circumscribed_disk(center, radius: float) -> Polygon:
    """A regular polygon containing the closed disk: its edges lie cos(pi / N) of its vertex
    radius from the centre, so vertices at (radius + margin) / cos(pi / N) put them outside."""
    angle = np.arange(_DISK_VERTICES) * (2 * math.pi / _DISK_VERTICES)
    vertex_radius = (radius + MARGIN) / math.cos(math.pi / _DISK_VERTICES)
    return Polygon(np.asarray(center) + vertex_radius * np.stack([np.cos(angle), np.sin(angle)], axis=1))


def check_reach(scene: Scene, query: Query) -> Certificate | None:
    lengths = scene.arm.link_lengths
    total = scene.arm.total_length
    distance = math.hypot(*query.goal)
    if distance - query.goal_tolerance > total + MARGIN:
        return Certificate(0, Reason.GOAL_BEYOND_REACH,
                           {"goal_distance": distance, "total_length": total,
                            "goal_tolerance": query.goal_tolerance},
                           f"the goal is {distance:.3f} m from the base, the arm reaches {total:.3f} m")
    inner = max(0.0, 2 * max(lengths) - total)
    if distance + query.goal_tolerance < inner - MARGIN:
        return Certificate(0, Reason.GOAL_INSIDE_INNER_REACH,
                           {"goal_distance": distance, "inner_radius": inner,
                            "goal_tolerance": query.goal_tolerance},
                           f"the goal is {distance:.3f} m from the base, the tip stays {inner:.3f} m away")
    return None


# the goal-region overlay's pieces (rectangles, corner and circle polygons, polygons) are
# limited to about this many vertices: GEOS's union grows faster than linearly (16 disjoint
# 1024-point stars 0.66 s, 4096-point ones 5.6 s) and cannot be interrupted, so beyond it the
# obstacles are not grown (an inner set still), and beyond it even ungrown no overlay is built
MAX_OVERLAY_VERTICES = 20000


def _vertex_radius(radius: float) -> float:
    """How far from its centre ``_circumscribed_disk(centre, radius)`` reaches (its vertices)."""
    return (radius + MARGIN) / math.cos(math.pi / _DISK_VERTICES)


def goal_region_obstacles(obstacles, grow: float, total_length: float, tolerance: float) -> tuple:
    """(the obstacles that can matter to ``check_goal_region``, the radius about the base beyond
    which nothing does).

    The certificate looks at two regions: the reach disk (a polygon reaching
    ``_vertex_radius(total + tolerance)`` from the base) and the goal's disk (reaching
    ``_vertex_radius(tolerance)`` from a goal that ``check_reach`` let through, so at most
    total + tolerance + MARGIN from the base). Both lie within ``_vertex_radius(total +
    2 tolerance + 2 MARGIN)`` of the base. Every piece of an obstacle's grown union lies within
    ``grow`` of the obstacle, so an obstacle farther than that radius plus ``grow`` from the base
    (by ``obstacle_union.base_distance_bound``, which errs low: no obstacle that comes nearer is dropped)
    meets neither region. Leaving it out changes neither verdict: the goal disk lies in the union
    iff it lies in the union of the pieces that meet it, the base lies in no far piece, and the
    reach disk minus the union is the reach disk minus the pieces that meet it, with the same
    components. (A goal farther out than check_reach allows would only lose pieces it meets:
    fewer claims, never a false one.) So far obstacles, a scene's far clutter, cost nothing; the
    radius depends on the arm and the tolerance only, so the overlay's cache serves every goal."""
    radius = _vertex_radius(total_length + 2 * tolerance + MARGIN) + grow
    radius = radius * (1 + 1e-9) + 1e-9   # the disks' float vertices may sit an ulp farther out
    return tuple(o for o in obstacles if base_distance_bound(o) <= radius), radius


def _overlay_vertices(obstacles, grow: float) -> int:
    """About how many vertices ``obstacle_union(obstacles, grow)`` unites (an upper bound)."""
    count = 0
    for obstacle in obstacles:
        if isinstance(obstacle, Circle):
            count += 64
        else:
            vertices = len(obstacle.shell) + sum(len(h) for h in obstacle.holes)
            count += vertices * (1 + (4 + 64 if grow > 0 else 0))
    return count


@functools.lru_cache(maxsize=16)
def grown_union(obstacles: tuple, grow: float, within: float = math.inf):
    """``obstacle_union`` (an inner approximation of the obstacles grown by ``grow``), per
    obstacle set, not per query: every plan of a scene asks the same."""
    return obstacle_union(obstacles, grow, within)


def capped_grown_union(obstacles: tuple, grow: float, within: float = math.inf):
    """(``grown_union``, the growth it used), within MAX_OVERLAY_VERTICES: beyond it the
    obstacles are not grown (they lie inside their offset: an inner set still, a weaker one), and
    beyond it even ungrown the union is None (GEOS's union cannot be interrupted: no union is
    built that would not fit a budget; claim nothing from it)."""
    if grow > 0 and _overlay_vertices(obstacles, grow) > MAX_OVERLAY_VERTICES:
        grow = 0.0
    if _overlay_vertices(obstacles, grow) > MAX_OVERLAY_VERTICES:
        return None, grow
    return grown_union(obstacles, grow, within), grow


@functools.lru_cache(maxsize=16)
def _goal_region_sets(obstacles: tuple, grow: float, reach_radius: float, within: float = math.inf):
    """(grown obstacles, the base's part of the free reach disk or None when the base is
    blocked): per obstacle set, not per query, as every plan of a scene asks the same.
    ``within``: the radius about the base beyond which the union is not needed
    (``goal_region_obstacles``); pieces beyond it are left out."""
    grown = grown_union(obstacles, grow, within)
    if grown.intersects(Point(0.0, 0.0)):
        return grown, None
    free = _circumscribed_disk((0.0, 0.0), reach_radius).difference(grown)
    parts = getattr(free, "geoms", [free])
    return grown, next((p for p in parts if p.intersects(Point(0.0, 0.0))), None)


def check_goal_region(scene: Scene, query: Query) -> Certificate | None:
    """Goal inside an obstacle, or in a free region of the plane cut off from the base."""
    if not scene.obstacles:
        return None
    # an inner approximation of the obstacles grown by the link radius (less a margin for the
    # overlay's rounding): "goal inside" and "goal cut off" claimed from it hold for the true set.
    # The free set is over-approximated (an outer reach disk minus that inner set), so the
    # base's part of it contains every point the arm can truly sweep from the base.
    grow = max(0.0, scene.arm.link_radius - MARGIN)
    reach_radius = scene.arm.total_length + query.goal_tolerance
    near, within = goal_region_obstacles(scene.obstacles, grow, scene.arm.total_length, query.goal_tolerance)
    if not near:
        return None
    evidence = {"goal_tolerance": query.goal_tolerance, "link_radius": scene.arm.link_radius}
    requested = grow
    grown, grow = capped_grown_union(near, grow, within)
    if grown is None:
        return None   # too large an overlay to fit a budget: claim nothing (the stages may prove)
    if grow != requested:
        evidence["grown_by"] = grow
    grown, base_part = _goal_region_sets(near, grow, reach_radius, within)
    goal_disk = _circumscribed_disk(query.goal, query.goal_tolerance)
    if grown.contains(goal_disk):
        return Certificate(0, Reason.GOAL_IN_OBSTACLE, evidence,
                           "every tip position within the tolerance lies inside an obstacle"
                           + (" grown by the link radius" if grow > 0 else ""))
    if base_part is None:
        return None  # the base is blocked: the start check reports that
    if not base_part.intersects(goal_disk):
        evidence["goal_to_base_region"] = float(base_part.distance(Point(query.goal)))
        return Certificate(0, Reason.GOAL_REGION_DISCONNECTED, evidence,
                           "obstacles separate the goal from the base in the workspace, and the "
                           "arm is a connected curve from base to tip")
    return None


def check_start(contacts: np.ndarray, float_clearances: np.ndarray) -> Certificate | None:
    """The start collides: some link certainly meets an obstacle (``ArmChecker.link_contacts``:
    obstacles are closed, touching a polygon is contact, the convention the independent checker
    shares; a float distance counts only beyond its rounding). A start near an obstacle that
    neither this nor the certain clearances decide is answered unknown by the planner."""
    if not contacts.any():
        return None
    link = int(np.argmax(contacts))
    return Certificate(0, Reason.START_IN_COLLISION,
                       {"link": link + 1, "clearance": float(float_clearances[link])},
                       f"the start configuration collides (link {link + 1})")


def check_stage(scene: Scene, query: Query, stage: StageWorkspace, resolution: dict) -> Certificate | None:
    """Stage m: the goal's tolerance disk is farther than the remaining reach from every possible
    tip of link m. R_mR is the projection of the start's component (fiber_lift), so this is also
    the stage where the start's component stops reaching the goal."""
    if not stage.certifiable:
        return None   # a lift lost the start's own pair to rounding: its sets prove nothing
    lengths = scene.arm.link_lengths
    remaining = float(sum(lengths[stage.stage:]))
    distance = stage.distance_to(query.goal)
    if distance - query.goal_tolerance <= remaining + MARGIN * (1 + remaining):
        return None
    what = (f"R_{stage.stage}R" if stage.stage < scene.arm.n else "the possibly reachable tip positions")
    components = stage.evidence.get("components")
    source = ("" if components is None else
              f" (the projection of the start's component, one of {components} "
              + (f"in R_{stage.stage - 1}R x S^1)" if stage.stage > 2 else "of the base stage)"))
    return Certificate(stage.stage, Reason.GOAL_OUT_OF_STAGE_REACH,
                       {"goal_distance_to_stage_set": distance, "remaining_reach": remaining,
                        "goal_tolerance": query.goal_tolerance, "stage_cells": stage.cell_count,
                        **{f"stage_{name}": value for name, value in stage.evidence.items()},
                        **resolution},
                       f"stage {stage.stage}: the goal is {distance:.3f} m from {what}{source}, "
                       f"farther than the remaining reach {remaining:.3f} m")


def check_stage_disks(scene: Scene, query: Query, stage: int, points: np.ndarray, uncertainty: float,
                      evidence: dict, source: str) -> Certificate | None:
    """The stage rule for a set given as disks (points, uncertainty) that hold every possible
    tip of link ``stage``: no lattice between the samples and the proof, so it costs what the
    samples cost (the base stage's proofs before its workspaces exist). ``source`` says in
    words what the disks cover."""
    if not len(points):
        return None   # nothing holds the start: only rounding can say so, claim nothing
    remaining = float(sum(scene.arm.link_lengths[stage:]))
    distance = max(0.0, float(np.linalg.norm(points - np.asarray(query.goal), axis=1).min()) - uncertainty)
    if distance - query.goal_tolerance <= remaining + MARGIN * (1 + remaining):
        return None
    return Certificate(stage, Reason.GOAL_OUT_OF_STAGE_REACH,
                       {"goal_distance_to_stage_set": distance, "remaining_reach": remaining,
                        "goal_tolerance": query.goal_tolerance, "stage_samples": len(points),
                        "stage_uncertainty": uncertainty, **evidence},
                       f"stage {stage}: the goal is {distance:.3f} m from every possible position of "
                       f"joint {stage + 1} ({source}), farther than the remaining reach {remaining:.3f} m")
