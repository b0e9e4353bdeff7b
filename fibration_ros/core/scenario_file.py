"""The scenario file format (docs/scenario_format.md): a YAML mapping read into a ``Scenario``,
an arm, its obstacles, an occupancy grid beside them and one query, each value validated by the
model types of ``core/scene`` and ``core/occupancy_grid``.

Every key of the file, of its robot, of each obstacle entry and of its grid is known or
refused: a misspelt key would otherwise be ignored, and the scene planned without what it meant
to say (a file whose ``obstacles`` is spelt ``obstacle`` planned among no obstacles at all).

The grid's keys: ``occupancy`` is a map_server map, ``{map: FILE}`` (the map's YAML, relative to
the scenario's folder), or the message's fields inline, ``{resolution, origin: [x, y, yaw], width,
height, data}``; either may add ``occupied_threshold`` and ``free_threshold`` (the message's
values 0..100, default 65 and 25). ``unknown_space`` is ``two_sided`` (the default), ``obstacle``
or ``free``, and only comes with ``occupancy``.
"""
from __future__ import annotations

import difflib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Sequence

from fibration_ros.core.map_server_map import load_map
from fibration_ros.core.occupancy_grid import (DEFAULT_FREE_THRESHOLD, DEFAULT_OCCUPIED_THRESHOLD, GridCells,
                                               OccupancyGrid, UnknownSpace, classify, occupancy_grid,
                                               thresholds, unknown_space)
from fibration_ros.core.scene import (DEFAULT_GOAL_JOINT_TOLERANCE, DEFAULT_GOAL_ORIENTATION_TOLERANCE,
                                      DEFAULT_GOAL_TOLERANCE, Arm, Obstacle, Query, Scene, SceneError,
                                      circle_obstacle, polygon_obstacle)

# the keys of a scenario file (proof: free text saying how ``expect`` was proved)
SCENARIO_KEYS = ("name", "description", "expect", "proof", "robot", "obstacles", "occupancy", "unknown_space",
                 "start", "goal", "goal_tolerance", "goal_orientation_tolerance", "goal_joints",
                 "goal_joint_tolerance")
ROBOT_KEYS = ("link_lengths", "joint_names", "link_radius", "joint_limits")
OBSTACLE_KEYS = ("circle", "polygon", "holes", "name")
CIRCLE_KEYS = ("center", "radius")
POSE_KEYS = ("x", "y", "theta")
INLINE_GRID_KEYS = ("resolution", "origin", "width", "height", "data")
THRESHOLD_KEYS = ("occupied_threshold", "free_threshold")


def check_keys(mapping: dict, known: Sequence[str], where: str | None, source: str = "") -> None:
    """Refuse the first key of ``mapping`` that is not one of ``known``: the message names the
    key, ``where`` it is (None: the file's own keys), the file (``source``, when known) and the
    known key closest to it."""
    for key in mapping:
        name = str(key)
        if name in known:
            continue
        close = difflib.get_close_matches(name, list(known), n=1, cutoff=0.6)
        hint = f" (did you mean '{close[0]}'?)" if close else ""
        raise SceneError(f"unknown key '{name}' in {_place(where, source)}{hint}; the keys there are "
                         + ", ".join(known))


def _place(where: str | None, source: str) -> str:
    if where is None:
        return source or "the scenario"
    return f"{where} of {source}" if source else where


def check_scenario_keys(data: dict, source: str = "", unread: dict[str, str] | None = None) -> None:
    """The file's own keys: each known. ``unread``: known keys its reader does not honour (key:
    why), refused rather than ignored (the node's obstacles_file reads no occupancy grid: its
    scene would be planned as if the map were empty)."""
    for key, why in (unread or {}).items():
        if key in data:
            raise SceneError(f"'{key}' in {_place(None, source)}: {why}")
    check_keys(data, SCENARIO_KEYS, None, source)


def parse_goal(data: dict, start: tuple, source: str = "") -> Query:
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
        check_keys(goal, POSE_KEYS, "the pose goal", source)
        if set(goal) != set(POSE_KEYS):
            raise SceneError(f"a pose goal is {{x: .., y: .., theta: ..}} (theta: the last link's absolute "
                             f"angle, rad), got keys {sorted(map(str, goal))}")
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
    occupancy: ScenarioOccupancy | None = field(default=None, compare=False)   # a grid beside the obstacles


@dataclass(frozen=True, eq=False)
class ScenarioOccupancy:
    """A scenario's grid, the thresholds that classify it and the model of its unknown space;
    ``source`` is the map file (or ``inline``), ``warnings`` what reading it warned about."""

    grid: OccupancyGrid
    unknown_space: UnknownSpace = UnknownSpace.TWO_SIDED
    occupied_threshold: int = DEFAULT_OCCUPIED_THRESHOLD
    free_threshold: int = DEFAULT_FREE_THRESHOLD
    source: str = "inline"
    warnings: tuple[str, ...] = ()

    def cells(self) -> GridCells:
        return classify(self.grid, self.occupied_threshold, self.free_threshold)


def _grid(entry: dict, folder: Path) -> tuple[OccupancyGrid, str, tuple[str, ...]]:
    if "map" in entry:
        extra = sorted(set(entry) & set(INLINE_GRID_KEYS))
        if extra:
            raise SceneError(f"occupancy has both 'map' and the inline fields {extra}: give one")
        name = entry["map"]
        if not isinstance(name, str) or not name:
            raise SceneError(f"occupancy map must name a map_server map YAML, got {name!r}")
        path = Path(name).expanduser()
        read = load_map(path if path.is_absolute() else folder / path)
        return read.grid, read.source, read.warnings
    missing = [key for key in INLINE_GRID_KEYS if key not in entry]
    if missing:
        raise SceneError(f"occupancy needs 'map: FILE' or the fields {list(INLINE_GRID_KEYS)}; missing {missing}")
    grid = occupancy_grid(entry["resolution"], entry["origin"], entry["width"], entry["height"], entry["data"])
    return grid, "inline", ()


def parse_occupancy(data: dict, source: str = "") -> ScenarioOccupancy | None:
    """The ``occupancy`` and ``unknown_space`` keys of a scenario mapping (None without
    ``occupancy``); ``source``: the scenario's file, whose folder a map path is relative to."""
    entry = data.get("occupancy")
    if entry is None:
        if data.get("unknown_space") is not None:
            raise SceneError("unknown_space applies to an occupancy grid, and this scenario has no 'occupancy'")
        return None
    if not isinstance(entry, dict):
        raise SceneError(f"occupancy must be a mapping ({{map: FILE}} or the grid's fields), got {entry!r}")
    known = ("map", *INLINE_GRID_KEYS, *THRESHOLD_KEYS)
    unexpected = sorted(set(map(str, entry)) - set(known))
    if unexpected:
        close = difflib.get_close_matches(unexpected[0], known, n=1, cutoff=0.6)
        hint = f" (did you mean '{close[0]}'?)" if close else ""
        raise SceneError(f"occupancy of {_place(None, source)} has unknown keys {unexpected}{hint} (it takes map "
                         f"or {', '.join(INLINE_GRID_KEYS)}, and {', '.join(THRESHOLD_KEYS)})")
    occupied, free = thresholds(entry.get("occupied_threshold", DEFAULT_OCCUPIED_THRESHOLD),
                                entry.get("free_threshold", DEFAULT_FREE_THRESHOLD))
    model = unknown_space(data.get("unknown_space", UnknownSpace.TWO_SIDED.value))
    grid, origin, warnings = _grid(entry, Path(source).parent if source else Path("."))
    return ScenarioOccupancy(grid, model, occupied, free, origin, warnings)


def parse_obstacle(entry: Any, index: int, source: str = "") -> Obstacle:
    """One entry of ``obstacles``: a circle or a polygon (with optional holes), and a name."""
    if not isinstance(entry, dict):
        raise SceneError(f"obstacles[{index}] must be a mapping, got {entry!r}")
    check_keys(entry, OBSTACLE_KEYS, f"obstacles[{index}]", source)
    name = str(entry.get("name", f"obstacles[{index}]"))
    if "circle" in entry and "polygon" in entry:
        raise SceneError(f"obstacle '{name}' is either a 'circle' or a 'polygon', not both")
    if "circle" in entry:
        if "holes" in entry:
            raise SceneError(f"obstacle '{name}': 'holes' belong to a polygon, not to a circle")
        spec = entry["circle"]
        if isinstance(spec, dict):
            check_keys(spec, CIRCLE_KEYS, f"the circle of obstacles[{index}]", source)
        if not isinstance(spec, dict) or "center" not in spec or "radius" not in spec:
            raise SceneError(f"obstacle '{name}': circle needs center and radius")
        return circle_obstacle(spec["center"], spec["radius"], name)
    if "polygon" in entry:
        return polygon_obstacle(entry["polygon"], entry.get("holes", ()), name)
    raise SceneError(f"obstacle '{name}' must be a 'circle' or a 'polygon', got keys {sorted(map(str, entry))}")


def parse_obstacles(entries: Any, source: str = "") -> tuple[Obstacle, ...]:
    if entries is None:
        return ()
    if not isinstance(entries, list):
        raise SceneError(f"obstacles must be a list, got {type(entries).__name__}")
    return tuple(parse_obstacle(e, i, source) for i, e in enumerate(entries))


def parse_arm(robot: Any, source: str = "") -> Arm:
    if not isinstance(robot, dict) or "link_lengths" not in robot:
        raise SceneError("robot must be a mapping with link_lengths")
    check_keys(robot, ROBOT_KEYS, "robot", source)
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
    check_scenario_keys(data, source)
    for key in ("robot", "start"):
        if key not in data:
            raise SceneError(f"scenario is missing '{key}'")
    arm = parse_arm(data["robot"], source)
    if not isinstance(data["start"], (list, tuple)):
        raise SceneError(f"start must be a list of joint angles, got {data['start']!r}")
    query = parse_goal(data, tuple(data["start"]), source)
    query.check_against(arm)
    expect = data.get("expect")
    if expect is not None and expect not in ("feasible", "infeasible"):
        raise SceneError(f"expect must be 'feasible' or 'infeasible', got {expect!r}")
    return Scenario(name=str(data.get("name", Path(source).stem or "scenario")),
                    scene=Scene(arm, parse_obstacles(data.get("obstacles"), source)), query=query,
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
