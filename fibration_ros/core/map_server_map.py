"""``map_server`` maps: a YAML file and its image, read as nav2's map_server reads them.

The YAML names the ``image`` (relative to the YAML's folder unless absolute), ``resolution``
(m per pixel), ``origin`` [x, y, yaw] (the pose of the image's lower-left pixel), ``negate``,
``occupied_thresh``, ``free_thresh`` and ``mode`` (``trinary``, the default, ``scale`` or
``raw``). Each pixel's grey g reads as the occupancy p = 1 - g / 255 (p = g / 255 with
``negate``), in single precision as map_io.cpp computes it:
- trinary: p >= occupied_thresh is 100, p <= free_thresh 0, anything else -1 (unknown);
- scale: the same, except that p between the thresholds is scaled linearly onto 0..100;
- raw: the grey itself, any value outside 0..100 being -1.
In trinary and scale a pixel that is not fully opaque is unknown. The image's rows run down
from the top, the grid's up from the origin, so the last image row is grid row 0.

Grey 205, which nav2's map savers write for unseen cells, reads as p = 0.19608: unknown only
while free_thresh lies below that, as the savers' 0.196 does; the 0.25 they wrote until 2025 makes
every unseen cell free. Such a map is read as map_server reads it, with a warning.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from fibration_ros.core.occupancy_grid import MAX_GRID_CELLS, OccupancyGrid, occupancy_grid
from fibration_ros.core.scene import SceneError

MODES = ("trinary", "scale", "raw")
# the grey nav2's map savers write for unknown cells (trinary)
UNSEEN_GREY = 205


@dataclass(frozen=True, eq=False)
class MapFile:
    """A map read from its YAML: the grid map_server would publish, and what to warn about."""

    grid: OccupancyGrid
    source: str
    mode: str
    warnings: tuple[str, ...] = ()


def _yaml_number(document: dict, key: str, path: Path) -> float:
    value = document[key]
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise SceneError(f"map {path}: '{key}' must be a finite number, got {value!r}")
    return float(value)


def read_map_yaml(path: Path) -> dict:
    """The load parameters of a map YAML, checked as map_io.cpp's loadMapYaml does (every key but
    ``mode`` required; keys it does not read are ignored, as there)."""
    import yaml

    try:
        document = yaml.safe_load(path.read_text())
    except OSError as error:
        raise SceneError(f"cannot read map {path}: {error.strerror or error}") from None
    except UnicodeDecodeError:
        raise SceneError(f"map {path} is not UTF-8 text (a map YAML: image, resolution, origin, ...)") from None
    except yaml.YAMLError as error:
        raise SceneError(f"map {path} is not valid YAML: {error}".splitlines()[0]) from None
    if not isinstance(document, dict):
        raise SceneError(f"map {path} must be a YAML mapping (image, resolution, origin, ...)")
    missing = [key for key in ("image", "resolution", "origin", "negate", "occupied_thresh", "free_thresh")
               if key not in document]
    if missing:
        raise SceneError(f"map {path} is missing {', '.join(repr(key) for key in missing)}")
    image = document["image"]
    if not isinstance(image, str) or not image:
        raise SceneError(f"map {path}: 'image' must name the image file, got {image!r}")
    mode = document.get("mode", "trinary")
    if not isinstance(mode, str) or mode.lower() not in MODES:
        raise SceneError(f"map {path}: 'mode' must be one of {', '.join(MODES)}, got {mode!r}")
    negate = document["negate"]
    if not isinstance(negate, (bool, int)):
        raise SceneError(f"map {path}: 'negate' must be 0 or 1, got {negate!r}")
    origin = document["origin"]
    if not isinstance(origin, list) or len(origin) != 3:
        raise SceneError(f"map {path}: 'origin' must be [x, y, yaw], got {origin!r}")
    return {"image": path.parent / image, "mode": mode.lower(), "negate": bool(negate),
            "resolution": document["resolution"], "origin": origin,
            "occupied_thresh": _yaml_number(document, "occupied_thresh", path),
            "free_thresh": _yaml_number(document, "free_thresh", path)}


def read_image(path: Path) -> tuple[np.ndarray, np.ndarray | None]:
    """The image's grey (rows from the top, uint8) and its alpha (None when it has none), read
    with Pillow. A colour image whose channels differ is refused: map_server's grey of it is
    ImageMagick's, which is not reproduced here."""
    from PIL import Image, UnidentifiedImageError

    try:
        with Image.open(path) as image:
            _check_size(path, *image.size)   # from the header, before a pixel is decoded
            image.load()
            mode = image.mode
            if mode in ("P", "PA"):
                image = image.convert("RGBA" if "transparency" in image.info or mode == "PA" else "RGB")
            elif mode == "1":
                image = image.convert("L")
            pixels = np.asarray(image)
            mode = image.mode
    except FileNotFoundError:
        raise SceneError(f"map image {path} does not exist") from None
    except Image.DecompressionBombError as error:   # Pillow's own, far larger limit, checked as it opens
        raise SceneError(f"map image {path} has more pixels than the {MAX_GRID_CELLS} this planner reads "
                         f"({error})") from None
    except (OSError, UnidentifiedImageError, ValueError) as error:
        raise SceneError(f"cannot read map image {path}: {error}") from None
    if mode == "L":
        return pixels, None
    if mode == "LA":
        return pixels[..., 0], pixels[..., 1]
    if mode in ("RGB", "RGBA"):
        colour = pixels[..., :3]
        if not ((colour == colour[..., :1]).all()):
            raise SceneError(f"map image {path} is in colour: save it as greyscale (map_server turns colours "
                             "grey by ImageMagick's weights, which this reader does not reproduce)")
        return colour[..., 0], (pixels[..., 3] if mode == "RGBA" else None)
    raise SceneError(f"map image {path} has pixel format {mode}: only 8-bit grey or RGB(A) images are read "
                     "(save the map with 8 bits per pixel)")


def _check_size(path: Path, width: int, height: int) -> None:
    if width * height > MAX_GRID_CELLS:
        raise SceneError(f"map image {path} has {width} x {height} pixels, more than the {MAX_GRID_CELLS} this "
                         "planner reads (crop the map to the arm's workcell)")


def _round_half_away(values: np.ndarray) -> np.ndarray:
    """std::round on non-negative floats (halves away from zero), exactly: x - floor(x) is exact."""
    low = np.floor(values)
    return np.where(values - low >= 0.5, low + 1, low)


def cell_values(grey: np.ndarray, alpha: np.ndarray | None, mode: str, negate: bool,
                occupied_thresh: float, free_thresh: float) -> np.ndarray:
    """The message's values of each pixel (int8, rows as in the image), as map_io.cpp's
    loadMapFromFile computes them: single precision, the thresholds rounded to single as Eigen
    compares them."""
    if mode == "raw":
        values = grey.astype(np.int8)   # the C cast: greys above 127 wrap to negative values
        return np.where((values < 0) | (values > 100), np.int8(-1), values)
    occupancy = grey.astype(np.float32) / np.float32(255.0)
    if not negate:
        occupancy = np.float32(1.0) - occupancy
    occupied_t, free_t = np.float32(occupied_thresh), np.float32(free_thresh)
    values = np.full(grey.shape, -1, dtype=np.int8)
    values[occupancy >= occupied_t] = 100
    values[occupancy <= free_t] = 0
    if mode == "scale":
        between = (occupancy > free_t) & (occupancy < occupied_t)
        scaled = (occupancy[between] - free_t) / np.float32(occupied_thresh - free_thresh) * np.float32(100.0)
        values[between] = _round_half_away(scaled).astype(np.int8)
    if alpha is not None:
        values[alpha < 255] = -1
    return values


def unseen_read_free(parameters: dict, grey: np.ndarray, alpha: np.ndarray | None) -> int:
    """How many opaque pixels of the grey map savers write for unseen cells a trinary map's
    thresholds read as free (0 for other modes)."""
    if parameters["mode"] != "trinary":
        return 0
    probe = cell_values(np.array([UNSEEN_GREY], dtype=np.uint8), None, "trinary", parameters["negate"],
                        parameters["occupied_thresh"], parameters["free_thresh"])
    if probe[0] != 0:
        return 0
    unseen = grey == UNSEEN_GREY
    if alpha is not None:
        unseen &= alpha == 255
    return int(unseen.sum())


def load_map(path: Any) -> MapFile:
    """The grid of a map_server map YAML, as map_server publishes it (``SceneError`` naming what
    is wrong otherwise), with a warning when a trinary map's thresholds turn unseen cells free."""
    path = Path(path).expanduser()
    parameters = read_map_yaml(path)
    grey, alpha = read_image(parameters["image"])
    values = cell_values(grey, alpha, parameters["mode"], parameters["negate"],
                         parameters["occupied_thresh"], parameters["free_thresh"])
    height, width = values.shape
    try:
        grid = occupancy_grid(parameters["resolution"], parameters["origin"], width, height, values[::-1])
    except SceneError as error:
        raise SceneError(f"map {path}: {error}") from None
    warnings = []
    turned_free = unseen_read_free(parameters, grey, alpha)
    if turned_free:
        warnings.append(f"map {path}: free_thresh {parameters['free_thresh']:g} reads grey {UNSEEN_GREY}, the "
                        f"unseen cells of a saved map (occupancy 0.196), as free: {turned_free} unseen cells "
                        f"are planned as free space (map_server reads them so too); free_thresh 0.196 keeps "
                        f"them unknown")
    return MapFile(grid, str(path), parameters["mode"], tuple(warnings))
