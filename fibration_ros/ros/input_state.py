"""The node's input state: settings, obstacles, start and goal as the latest accepted messages
left them, why the latest refused ones were refused, and consistent snapshots for planning.

Input callbacks write here and planning jobs read snapshots, from different threads: every
access goes through one lock, and a snapshot is a frozen copy.
"""
from __future__ import annotations

import threading
import time
from collections import Counter
from dataclasses import dataclass, field

import numpy as np

from fibration_ros.core.densify import densify
from fibration_ros.core.joint_space import joint_delta
from fibration_ros.core.occupancy_grid import OccupancyGrid
from fibration_ros.core.scene import Obstacle, Scene
from fibration_ros.planner.plan_request import GridInput
from fibration_ros.planner.recheck import ON_TRAJECTORY_RAD
from fibration_ros.ros.settings import Settings
from fibration_ros.ros.start_and_goal import describe_goal


@dataclass(frozen=True)
class GoalSource:
    """Where a goal came from: ``topic`` (or "the goal parameter"), and its ``number`` among the
    goals the node accepted."""

    topic: str
    number: int


@dataclass(frozen=True)
class Snapshot:
    """Everything one planner call needs, copied under the lock so it cannot change midway."""

    settings: Settings
    dynamic: tuple[Obstacle, ...]
    start: tuple[float, ...] | None
    goal: tuple[float, ...] | None   # (x, y), a PoseGoal or a JointGoal (start_and_goal)
    # which obstacle set this is: the count of accepted obstacle changes (an occupancy grid's
    # included), and the header stamp of the latest accepted ~/obstacles or ~/occupancy_grid
    # message ("none" before any)
    obstacles_revision: int
    obstacles_stamp: str
    generation: int  # of the inputs: a refresh job for an older one is superseded
    joint_state_refused: str = ""  # why the latest joint state was refused, if it was
    goal_refused: str = ""  # why the latest ~/goal message was refused, if it was
    # where the goal came from: the topic or the goal parameter, its number among the goals the
    # node accepted
    goal_source: GoalSource | None = field(default=None, compare=False)
    # when it was taken (time.monotonic()): the answers' latency is counted from here
    taken_at: float = field(default_factory=time.monotonic, compare=False)
    grid: OccupancyGrid | None = None   # the newest accepted ~/occupancy_grid (None: none)

    @property
    def scene(self) -> Scene:
        return Scene(self.settings.arm, self.settings.static_obstacles + self.dynamic)

    @property
    def occupancy(self) -> GridInput | None:
        """The grid as the planner takes it: with the thresholds and the unknown-space model."""
        if self.grid is None:
            return None
        settings = self.settings
        return GridInput(self.grid, settings.occupied_threshold, settings.free_threshold, settings.unknown_space)

    def provenance(self) -> dict:
        extra = {"goal_refused": self.goal_refused} if self.goal_refused else {}
        return {"obstacles_revision": self.obstacles_revision,
                "obstacles_stamp": self.obstacles_stamp,
                "start": list(self.start) if self.start is not None else "none", **extra}

    def goal_note(self) -> str:
        """Which goal an answer is for, and whether a newer goal message was refused."""
        if self.goal is None:
            return ""
        note = f"; planned for {describe_goal(self.goal)}"
        if self.goal_refused:
            topic = self.goal_refused.split(":", 1)[0].replace("ignored ", "~/")
            topic = topic if topic in ("~/goal", "~/goal_pose", "~/goal_joints") else "~/goal"
            note += (f", the previous one: the newest {topic} message was refused "
                     f"({self.goal_refused})")
        source = self.goal_source
        if source is not None:
            # the goal this node held when the call came: with clients sharing the node, the
            # newest goal of any of them
            note += f", the newest goal when this call came (goal {source.number}, from {source.topic})"
        return note


def deviation(dense: np.ndarray, q: tuple[float, ...], limited: np.ndarray | None = None) -> float:
    """Max-joint distance from q to the nearest sample (continuous joints modulo 2 pi, the
    ``limited`` ones plainly)."""
    return float(np.abs(joint_delta(dense, q, limited)).max(axis=1).min())


def stamp_text(stamp) -> str:
    return f"{stamp.sec}.{stamp.nanosec:09d}"


class InputState:
    """The node's inputs (settings, obstacles, start, goal) under one lock: callbacks record and
    refuse, and ``snapshot`` copies what one planner call needs so it cannot change midway."""

    def __init__(self, settings: Settings):
        self._lock = threading.Lock()
        self._settings = settings
        self._dynamic: dict[int, Obstacle] = {}
        self._obstacles_revision = 0
        self._obstacles_stamp = "none"
        self._grid: OccupancyGrid | None = None
        self._start: tuple[float, ...] | None = None
        self._ignored_joints: list[str] = []
        self._goal = settings.goal
        self._goals = 0   # goals accepted so far
        self._goal_source = None if settings.goal is None else self._next_goal_source("the goal parameter")
        self._changes: set[str] = set()
        self._generation = 0  # bumped by every input change that may call for a replan
        # where the arm was meant to be for the latest plan (its path, or its start while it
        # runs): joint states far from it mean the arm left the plan. Set under the lock when
        # a plan is scheduled, so the joint states that follow compare with that plan's start.
        self._reference: np.ndarray | None = None
        # input -> why its latest message was refused (cleared by the next accepted one), and
        # the refusals since the last /diagnostics message, so that even one bad message in a
        # good stream shows up there once
        self._input_problems: dict[str, str] = {}
        self._recent_problems: dict[str, str] = {}
        self._refused: Counter = Counter()

    @property
    def settings(self) -> Settings:
        return self._settings

    @property
    def generation(self) -> int:
        return self._generation

    # ------------------------------------------------------------------ changes

    def apply_settings(self, settings: Settings, goal_changed: bool) -> None:
        with self._lock:
            if (settings.arm.joint_names, settings.robot.joint_offsets) != \
                    (self._settings.arm.joint_names, self._settings.robot.joint_offsets):
                self._start = None  # the old joint state does not describe the new joints
            self._settings = settings
            if goal_changed:
                self._goal = settings.goal
                self._goal_source = self._next_goal_source("the goal parameter")
                self._input_problems.pop("goal", None)  # the parameter set a goal since

    def apply_obstacle(self, key: int, obstacle: Obstacle | None, stamp) -> str | None:
        """Add, replace or (obstacle None) remove one dynamic obstacle; the refusal, if any."""
        with self._lock:
            limit = self._settings.max_obstacles
            full = obstacle is not None and key not in self._dynamic \
                and len(self._dynamic) >= limit
            known = True
            if obstacle is None:
                known = self._dynamic.pop(key, None) is not None
            elif not full:
                self._dynamic[key] = obstacle
            if not full and known:
                self._obstacles_revision += 1
                self._obstacles_stamp = stamp_text(stamp)
        if full:
            return (f"ignored obstacle id {key}: already {limit} dynamic obstacles "
                    "(max_obstacles); replace or remove known ids")
        if not known:
            return f"ignored removal of obstacle id {key}: no such id"
        return None

    def set_grid(self, grid: OccupancyGrid, stamp) -> bool:
        """Replace the occupancy grid; True when its cells or placement changed (a new obstacle
        set): a stream that republishes the same grid changes nothing."""
        with self._lock:
            if grid == self._grid:
                return False
            self._grid = grid
            self._obstacles_revision += 1
            self._obstacles_stamp = stamp_text(stamp)
            return True

    def clear_obstacles(self) -> tuple[int, int]:
        """Drop the dynamic obstacles: (how many were removed, how many static ones stay)."""
        with self._lock:
            removed = len(self._dynamic)
            self._dynamic.clear()
            if removed:
                self._obstacles_revision += 1
            return removed, len(self._settings.static_obstacles)

    def _next_goal_source(self, topic: str) -> GoalSource:
        self._goals += 1
        return GoalSource(topic, self._goals)

    def set_goal(self, goal: tuple[float, float], topic: str = "~/goal") -> bool:
        """Record a goal from ``topic``; True when it differs from the goal held."""
        with self._lock:
            changed = goal != self._goal
            self._goal = goal
            self._goal_source = self._next_goal_source(topic)
            return changed

    def set_start(self, start: tuple[float, ...], ignored: list[str]) -> bool:
        """Record a joint state; True when it calls for a replan (the first, or off the plan)."""
        with self._lock:
            first = self._start is None
            self._start = start
            self._ignored_joints = ignored
            # Only auto_replan cares where the arm went; flag once per plan, not per message.
            reference = self._reference
            moved = (self._settings.auto_replan and reference is not None
                     and "start" not in self._changes
                     and deviation(reference, start, self._settings.arm.limited)
                     > ON_TRAJECTORY_RAD)
        return first or moved

    def set_reference(self, positions: np.ndarray) -> None:
        self._reference = densify(positions, ON_TRAJECTORY_RAD / 2)

    def mark_changed(self, what: str) -> None:
        with self._lock:
            self._changes.add(what)
            self._generation += 1

    def take_changes(self) -> tuple[set[str], bool]:
        """The changes since the last call, and whether they are to be replanned for."""
        with self._lock:
            changes, self._changes = self._changes, set()
            return changes, self._settings.auto_replan

    # ------------------------------------------------------------------ refusals

    def reject(self, source: str, problem: str) -> bool:
        """Record a refused message; True when its reason differs from the last one's."""
        with self._lock:
            new = self._input_problems.get(source) != problem
            self._input_problems[source] = self._recent_problems[source] = problem
            self._refused[source] += 1
            return new

    def accept(self, source: str) -> None:
        with self._lock:
            self._input_problems.pop(source, None)

    # ------------------------------------------------------------------ reading

    def _snapshot_locked(self) -> Snapshot:
        return Snapshot(self._settings, tuple(self._dynamic[k] for k in sorted(self._dynamic)),
                        self._start, self._goal, self._obstacles_revision,
                        self._obstacles_stamp, self._generation,
                        self._input_problems.get("joint_states", ""),
                        self._input_problems.get("goal", ""), self._goal_source, grid=self._grid)

    def snapshot(self, to_plan: bool = False) -> Snapshot:
        """A copy of the inputs; ``to_plan``: a plan from its start is about to be scheduled."""
        with self._lock:
            snapshot = self._snapshot_locked()
            if to_plan and snapshot.start is not None and snapshot.goal is not None:
                self._reference = np.asarray([snapshot.start])
            return snapshot

    def report(self) -> tuple[Snapshot, list[str], dict, list[str]]:
        """For /diagnostics: the inputs, the refusals since the last report (sorted by input),
        refusal counts and ignored joints."""
        with self._lock:
            snapshot = self._snapshot_locked()
            reported = {**self._recent_problems, **self._input_problems}
            self._recent_problems = {}
            refused = dict(self._refused)
            ignored = list(self._ignored_joints)
        return snapshot, [reported[k] for k in sorted(reported)], refused, ignored
