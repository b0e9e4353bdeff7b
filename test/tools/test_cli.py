import json
import subprocess
import sys

import numpy as np

from oracles.independent_checker import interpolation_extremes
from repo_paths import SCENARIOS



def run(*args):
    return subprocess.run([sys.executable, "-m", "fibration_ros.tools.cli", *map(str, args)],
                          capture_output=True, text=True, timeout=120)


def test_json_output_is_one_object_with_the_documented_fields():
    done = run(SCENARIOS / "paper_3r.yaml", "--json")
    assert done.returncode == 0, done.stderr
    answer = json.loads(done.stdout)
    assert answer["status"] == "feasible"
    assert answer["joint_names"] == ["joint1", "joint2", "joint3"]
    positions, times = answer["trajectory"]["positions"], answer["trajectory"]["time_from_start"]
    assert len(positions) == len(times) > 2 and positions[0] == [0.3, 1.2, 0.5]
    assert all(b > a for a, b in zip(times, times[1:]))
    assert answer["certificate"] is None
    assert answer["stats"]["time_s"]["total"] > 0 and answer["stats"]["collision_checks"] > 0


def test_json_certificate_for_an_infeasible_scenario():
    answer = json.loads(run(SCENARIOS / "caged_base_5r.yaml", "--json").stdout)
    assert answer["status"] == "infeasible" and answer["trajectory"] is None
    assert isinstance(answer["certificate"]["stage"], int) and answer["certificate"]["reason"]


def test_overrides_and_human_output():
    done = run(SCENARIOS / "paper_3r.yaml", "--goal", "5", "5")
    assert done.returncode == 0 and "infeasible" in done.stdout and "goal_beyond_reach" in done.stdout


def test_bad_input_exits_2_with_one_line():
    for args in [("/no/such/file.yaml",), (SCENARIOS / "paper_3r.yaml", "--start", "1", "2"),
                 (SCENARIOS / "paper_3r.yaml", "--base-grid", "5")]:
        done = run(*args)
        assert done.returncode == 2
        assert done.stdout == "" and len(done.stderr.strip().splitlines()) == 1, done.stderr


def test_the_cli_times_with_jerk_limits_and_refuses_bad_ones():
    done = run(SCENARIOS / "paper_3r.yaml", "--json", "--max-joint-velocity", "0.5,0.8,1.0",
                   "--max-joint-acceleration", "0.7", "--max-joint-jerk", "2,3,4")
    assert done.returncode == 0, done.stderr
    trajectory = json.loads(done.stdout)["trajectory"]
    t, q, v, a = (np.array(trajectory[key]) for key in ("time_from_start", "positions", "velocities", "accelerations"))
    peaks = interpolation_extremes(t, q, v, a)
    assert np.all(peaks["jerk"] <= [2, 3, 4]) and np.all(peaks["acceleration"] <= 0.7)
    assert np.all(peaks["velocity"] <= [0.5, 0.8, 1.0])
    free = json.loads(run(SCENARIOS / "paper_3r.yaml", "--json", "--max-joint-acceleration", "0.7").stdout)
    assert free["trajectory"]["time_from_start"][-1] < t[-1]
    for bad in (["--max-joint-jerk", "0"], ["--max-joint-jerk", "1,2"], ["--max-joint-jerk", "inf"]):
        done = run(SCENARIOS / "paper_3r.yaml", *bad)
        assert done.returncode == 2 and done.stdout == "" and len(done.stderr.strip().splitlines()) == 1, done.stderr
