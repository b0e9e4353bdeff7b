"""The scenario keys of an occupancy grid: ``occupancy`` and ``unknown_space``.

``occupancy`` is a map_server map, ``{map: FILE}`` (the map's YAML, relative to the scenario's
folder), or the message's fields inline, ``{resolution, origin: [x, y, yaw], width, height,
data}``; either may add ``occupied_threshold`` and ``free_threshold`` (the message's values
0..100, default 65 and 25). ``unknown_space`` is ``two_sided`` (the default), ``obstacle`` or
``free``, and only comes with ``occupancy``. Anything else is refused with the key it names.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from fibration_ros.core.map_server_map import load_map
from fibration_ros.core.occupancy_grid import (DEFAULT_FREE_THRESHOLD, DEFAULT_OCCUPIED_THRESHOLD, GridCells,
                                               OccupancyGrid, UnknownSpace, classify, occupancy_grid,
                                               thresholds, unknown_space)
from fibration_ros.core.scene import SceneError

INLINE_KEYS = ("resolution", "origin", "width", "height", "data")
THRESHOLD_KEYS = ("occupied_threshold", "free_threshold")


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
        extra = sorted(set(entry) & set(INLINE_KEYS))
        if extra:
            raise SceneError(f"occupancy has both 'map' and the inline fields {extra}: give one")
        name = entry["map"]
        if not isinstance(name, str) or not name:
            raise SceneError(f"occupancy map must name a map_server map YAML, got {name!r}")
        path = Path(name).expanduser()
        read = load_map(path if path.is_absolute() else folder / path)
        return read.grid, read.source, read.warnings
    missing = [key for key in INLINE_KEYS if key not in entry]
    if missing:
        raise SceneError(f"occupancy needs 'map: FILE' or the fields {list(INLINE_KEYS)}; missing {missing}")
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
    unexpected = sorted(set(map(str, entry)) - {"map", *INLINE_KEYS, *THRESHOLD_KEYS})
    if unexpected:
        raise SceneError(f"occupancy has unknown keys {unexpected} (it takes map or {', '.join(INLINE_KEYS)}, "
                         f"and {', '.join(THRESHOLD_KEYS)})")
    occupied, free = thresholds(entry.get("occupied_threshold", DEFAULT_OCCUPIED_THRESHOLD),
                                entry.get("free_threshold", DEFAULT_FREE_THRESHOLD))
    model = unknown_space(data.get("unknown_space", UnknownSpace.TWO_SIDED.value))
    folder = Path(source).parent if source else Path(".")
    grid, origin, warnings = _grid(entry, folder)
    return ScenarioOccupancy(grid, model, occupied, free, origin, warnings)
