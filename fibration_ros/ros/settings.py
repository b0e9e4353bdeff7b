"""The node's parameters, validated as one set into ``Settings``.

A set that cannot be used raises ``InputError`` (``ObstaclesFileError`` for obstacles_file) with
a one-line reason. The parameters' declarations, defaults and ranges are in ``parameters``.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

from fibration_ros.ros.field_checks import InputError, finite_number
from fibration_ros.ros.obstacle_messages import MAX_POLYGON_POINTS
from fibration_ros.ros.obstacles_file import MAX_OBSTACLES_FILE_BYTES, load_static_obstacles
from fibration_ros.ros.robot import Robot, robot_from_parameters
from fibration_ros.ros.start_and_goal import check_goal
from fibration_ros.core.occupancy_grid import (DEFAULT_FREE_THRESHOLD, DEFAULT_OCCUPIED_THRESHOLD, UnknownSpace,
                                               thresholds, unknown_space)
from fibration_ros.core.resolution import Resolution
from fibration_ros.core.scene import Arm, Obstacle, SceneError

DURABILITIES = ("volatile", "transient_local")


@dataclass(frozen=True)
class Settings:
    """The node's validated parameters: only ever replaced whole, by a set that passed."""

    robot: Robot  # the arm, its limits and joint offsets (robot)
    base_frame: str
    obstacles_file: str
    static_obstacles: tuple[Obstacle, ...]
    goal: tuple[float, float] | None
    goal_tolerance: float
    resolution: Resolution
    auto_replan: bool
    obstacles_durability: str
    planning_timeout: float
    max_obstacles: int
    max_polygon_points: int
    max_obstacles_file_bytes: int
    # the pose goal's last-link angle (rad) and the joint goal's per-joint tolerance (rad)
    goal_orientation_tolerance: float = 0.02
    goal_joint_tolerance: float = 0.01
    seed: int = 0  # the search's random draws
    # how the cells of ~/occupancy_grid are read, and what its unknown cells count as
    occupied_threshold: int = DEFAULT_OCCUPIED_THRESHOLD
    free_threshold: int = DEFAULT_FREE_THRESHOLD
    unknown_space: UnknownSpace = UnknownSpace.TWO_SIDED

    @property
    def arm(self) -> Arm:
        return self.robot.arm


def settings_from_parameters(values: Mapping[str, Any]) -> Settings:
    """Validate a complete set of parameter values (None = not set) into ``Settings``."""
    try:
        robot = robot_from_parameters(values)
    except SceneError as error:
        raise InputError(str(error)) from None
    base_frame = str(values["base_frame"]).strip()
    if not base_frame:
        raise InputError("base_frame must not be empty")
    goal = values["goal"]
    if goal is not None and len(goal) == 0:
        goal = None  # an empty array is how a parameter client clears the goal
    if goal is not None:
        if len(goal) != 2:
            raise InputError(f"goal must be [x, y], got {list(goal)}")
        goal = check_goal(goal[0], goal[1], "goal")
    durability = values["obstacles_durability"]
    if durability not in DURABILITIES:
        raise InputError(f"obstacles_durability must be one of {list(DURABILITIES)}, "
                         f"got {durability!r}")
    max_obstacles = _positive_int(values["max_obstacles"], "max_obstacles")
    max_points = _positive_int(values.get("max_polygon_points", MAX_POLYGON_POINTS),
                               "max_polygon_points")
    max_bytes = _positive_int(values.get("max_obstacles_file_bytes", MAX_OBSTACLES_FILE_BYTES),
                              "max_obstacles_file_bytes")
    timeout = finite_number(values["planning_timeout"], "planning_timeout")
    if timeout <= 0.0:
        raise InputError("planning_timeout must be positive")
    resolution = Resolution(base_grid=int(values["base_grid"]),
                            lattice_cell=finite_number(values["lattice_cell"], "lattice_cell"),
                            fiber_samples=int(values["fiber_samples"]),
                            search_step=finite_number(values["search_step"], "search_step"))
    return Settings(robot=robot, base_frame=base_frame,
                    obstacles_file=str(values["obstacles_file"]),
                    static_obstacles=load_static_obstacles(str(values["obstacles_file"]),
                                                           max_bytes, max_points),
                    goal=goal, resolution=resolution,
                    auto_replan=bool(values["auto_replan"]),
                    obstacles_durability=durability, planning_timeout=timeout,
                    max_obstacles=max_obstacles, max_polygon_points=max_points,
                    max_obstacles_file_bytes=max_bytes, seed=_seed(values.get("seed", 0)),
                    **_tolerances(values), **_grid_reading(values))


def _tolerances(values: Mapping[str, Any]) -> dict:
    """The goal's tolerances, each positive."""
    tolerances = {}
    for name, default in (("goal_tolerance", None), ("goal_orientation_tolerance", 0.02),
                          ("goal_joint_tolerance", 0.01)):
        value = finite_number(values[name] if default is None else values.get(name, default), name)
        if value <= 0.0:
            raise InputError(f"{name} must be positive, got {value}")
        tolerances[name] = value
    return tolerances


def _grid_reading(values: Mapping[str, Any]) -> dict:
    """How ~/occupancy_grid's cells are read: 0 <= free_threshold < occupied_threshold <= 100,
    and the model of its unknown space."""
    try:
        occupied, free = thresholds(values.get("occupied_threshold", DEFAULT_OCCUPIED_THRESHOLD),
                                    values.get("free_threshold", DEFAULT_FREE_THRESHOLD))
        model = unknown_space(values.get("unknown_space", UnknownSpace.TWO_SIDED.value))
    except SceneError as error:
        raise InputError(str(error)) from None
    return {"occupied_threshold": occupied, "free_threshold": free, "unknown_space": model}


def _seed(value: Any) -> int:
    if value is None:
        return 0
    if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value < 2**31:
        raise InputError(f"seed must be an integer in [0, 2^31), got {value!r}")
    return value


def _positive_int(value: Any, name: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise InputError(f"{name} must be a positive integer, got {value!r}")
    return value
