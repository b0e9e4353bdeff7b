"""A map far larger than the arm's reach: a SIDE x SIDE map_server map of 1 cm cells (free, one
occupied block and an unknown corner), read and planned two-sided for a 3R arm in this process.

    .venv/bin/python test/benchmarks/occupancy_large_map.py [--side 8192] [--budget 2]

Prints the time to read the map, the time to plan (the planner built and run, its kernels
compiled beforehand), the answer and the process's peak resident memory after each. Numbers are
measured on whatever machine runs it, under whatever load it has (printed).
"""
from __future__ import annotations

import argparse
import os
import resource
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np


def _write_map(folder: Path, side: int, resolution: float) -> Path:
    image = np.full((side, side), 254, np.uint8)
    image[side // 2 - 30: side // 2 - 20, side // 2: side // 2 + 50] = 0
    image[:100, :100] = 205
    (folder / "map.pgm").write_bytes(f"P5\n{side} {side}\n255\n".encode() + image.tobytes())
    half = side * resolution / 2
    (folder / "map.yaml").write_text(f"image: map.pgm\nresolution: {resolution}\norigin: [{-half}, {-half}, 0.3]\n"
                                     "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n")
    return folder / "map.yaml"


def _peak_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--side", type=int, default=8192)
    parser.add_argument("--budget", type=float, default=2.0)
    args = parser.parse_args(argv)
    warnings.simplefilter("ignore")
    from fibration_ros.core.map_server_map import load_map
    from fibration_ros.core.occupancy_grid import classify
    from fibration_ros.core.scene import Arm, Query, Scene
    from fibration_ros.planner.fibration_planner import prepare_search
    from fibration_ros.planner.unknown_space import UnknownSpacePlanner

    prepare_search()
    print(f"load average {os.getloadavg()[0]:.2f}, map {args.side} x {args.side} cells of 1 cm")
    with tempfile.TemporaryDirectory() as folder:
        path = _write_map(Path(folder), args.side, 0.01)
        began = time.perf_counter()
        grid = load_map(path).grid
        print(f"read  {time.perf_counter() - began:6.2f} s, peak {_peak_mb():5.0f} MB")
    arm = Arm((1.0, 0.8, 0.6), link_radius=0.02)
    began = time.perf_counter()
    result = UnknownSpacePlanner(Scene(arm), classify(grid)).plan(Query((0.0, 0.5, 0.5), (1.5, 0.5), 0.05),
                                                                  time_budget=args.budget)
    print(f"plan  {time.perf_counter() - began:6.2f} s, peak {_peak_mb():5.0f} MB: {result.status.value}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
