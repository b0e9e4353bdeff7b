"""Scenes with nothing in the way: no obstacles at all, or obstacles all beyond the arm's reach.
They must plan like any other scene (an empty scene once crashed the search margin)."""
import json
import math
import subprocess
import sys

import numpy as np
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from fibration_ros.planner import FibrationPlanner, Resolution
from fibration_ros.core.result import Reason, Status
from fibration_ros.core.scenario_file import parse_scenario
from fibration_ros.core.scene import Arm, Query, Scene, circle_obstacle, polygon_obstacle
from oracles.independent_checker import check_trajectory

COARSE = Resolution(base_grid=96, lattice_cell=0.08, fiber_samples=32, search_step=0.1, orientation_bins=32)


@st.composite
def unobstructed_problems(draw):
    n = draw(st.integers(2, 5))
    lengths = tuple(draw(st.floats(0.3, 1.0)) for _ in range(n))
    reach = sum(lengths)
    radius = draw(st.sampled_from([0.0, 0.05]))
    obstacles = []
    if draw(st.booleans()):   # obstacles all out of reach (clear of the thick tip as well)
        for index in range(draw(st.integers(1, 4))):
            angle = draw(st.floats(-math.pi, math.pi))
            size = draw(st.floats(0.05, 0.5))
            distance = reach + radius + size + draw(st.floats(0.01, 2.0))
            center = [distance * math.cos(angle), distance * math.sin(angle)]
            if draw(st.booleans()):
                obstacles.append(circle_obstacle(center, size, f"far{index}"))
            else:
                obstacles.append(polygon_obstacle([[center[0] + size * math.cos(angle + k * 2 * math.pi / 3),
                                                    center[1] + size * math.sin(angle + k * 2 * math.pi / 3)]
                                                   for k in range(3)], name=f"far{index}"))
    scene = Scene(Arm(lengths, link_radius=radius), tuple(obstacles))
    start = tuple(draw(st.floats(-math.pi, math.pi)) for _ in range(n))
    inner = max(0.0, 2 * max(lengths) - reach)
    where = draw(st.sampled_from(["annulus", "annulus", "beyond", "inside"]))
    tolerance = 0.02
    if where == "annulus":
        distance = draw(st.floats(inner + 0.05, reach - 0.05)) if reach - inner > 0.1 else 0.5 * (inner + reach)
    elif where == "beyond":
        distance = reach + tolerance + draw(st.floats(0.01, 1.0))
    else:
        if inner <= tolerance + 0.02:
            distance = 0.5 * (inner + reach)
            where = "annulus"
        else:
            distance = draw(st.floats(0.0, inner - tolerance - 0.01))
    angle = draw(st.floats(-math.pi, math.pi))
    return scene, Query(start, (distance * math.cos(angle), distance * math.sin(angle)), tolerance), where


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(unobstructed_problems())
def test_scenes_with_nothing_in_reach_plan_normally(problem):
    scene, query, where = problem
    result = FibrationPlanner(scene, COARSE, max_refinements=0).plan(query, time_budget=1.0)
    if where == "beyond":
        assert result.certificate.reason is Reason.GOAL_BEYOND_REACH
    elif where == "inside":
        assert result.certificate.reason is Reason.GOAL_INSIDE_INNER_REACH
    else:
        # nothing is in the way of any motion: a goal in the annulus is always found
        assert result.status is Status.FEASIBLE, result.message
        report = check_trajectory(scene, query, result.trajectory.positions)
        assert report.ok, report.detail


def test_the_command_line_plans_scenes_without_obstacles(tmp_path):
    base = {"robot": {"link_lengths": [1.0, 0.8, 0.5]}, "start": [0.2, 0.3, -0.4], "goal": [-1.2, 0.9]}
    variants = {"no_key": base, "empty_list": {**base, "obstacles": []},
                "far_only": {**base, "obstacles": [{"circle": {"center": [5.0, 5.0], "radius": 0.5}}]},
                "thick": {**base, "robot": {**base["robot"], "link_radius": 0.05}, "obstacles": []}}
    for name, data in variants.items():
        path = tmp_path / f"{name}.yaml"
        path.write_text(yaml.safe_dump(data))
        done = subprocess.run([sys.executable, "-m", "fibration_ros.tools.cli", str(path), "--json"],
                              capture_output=True, text=True, timeout=120)
        assert done.returncode == 0, (name, done.stderr)
        answer = json.loads(done.stdout)
        assert answer["status"] == "feasible", (name, answer.get("message"))
        scenario = parse_scenario(data)
        assert check_trajectory(scenario.scene, scenario.query, np.array(answer["trajectory"]["positions"])).ok
