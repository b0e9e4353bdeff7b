import math

import pytest

from fibration_ros.core.scenario_file import load_scenario, parse_scenario
from fibration_ros.core.scene import Arm, Query, SceneError, circle_obstacle, polygon_obstacle


def test_arm_defaults_and_validation():
    assert Arm((1.0, 0.5)).joint_names == ("joint1", "joint2")
    for lengths, message in [((1.0,), "at least 2"), ((1.0, 0.0), "positive"), ((1.0, -2.0), "positive"),
                             ((1.0, math.nan), "finite")]:
        with pytest.raises(SceneError, match=message):
            Arm(lengths)
    with pytest.raises(SceneError, match="joint_names has 1 entries"):
        Arm((1.0, 1.0), ("a",))
    with pytest.raises(SceneError, match="link_radius"):
        Arm((1.0, 1.0), (), -0.1)


@pytest.mark.parametrize("shell, message", [
    ([[0, 0], [1, 0]], "at least 3 distinct points"),
    ([[0, 0], [1, 0], [2, 0]], "zero area"),
    ([[0, 0], [1e-7, 0], [0, 1e-7]], "zero area"),
    ([[0, 0], [1, 1], [1, 0], [0, 1]], "not a simple polygon"),
    ([[0, 0], [1, math.nan], [1, 1]], "finite"),
    ([[0, 0], [1e9, 0], [1, 1]], "beyond"),
])
def test_bad_polygons_are_rejected_with_the_obstacle_named(shell, message):
    with pytest.raises(SceneError, match=message) as error:
        polygon_obstacle(shell, name="wall7")
    assert "wall7" in str(error.value)


def test_bad_circles_are_rejected():
    with pytest.raises(SceneError, match="zero area"):
        circle_obstacle([0, 0], 0.0, "c")
    with pytest.raises(SceneError, match="center"):
        circle_obstacle([0, math.inf], 1.0, "c")


def test_query_validation():
    with pytest.raises(SceneError, match="goal_tolerance"):
        Query((0, 0), (1, 1), 0.0)
    with pytest.raises(SceneError, match="start"):
        Query((0, math.nan), (1, 1))
    with pytest.raises(SceneError, match="start has 3"):
        Query((0, 0, 0), (1, 1)).check_against(Arm((1, 1)))


def test_scenario_parsing_and_errors(tmp_path):
    good = {"robot": {"link_lengths": [1, 1]}, "start": [0, 0], "goal": [1, 1],
            "obstacles": [{"circle": {"center": [3, 3], "radius": 0.2}},
                          {"polygon": [[0, 2], [1, 2], [1, 3]], "holes": []}]}
    scenario = parse_scenario(good)
    assert len(scenario.scene.obstacles) == 2 and scenario.query.goal_tolerance == 0.02
    with pytest.raises(SceneError, match="obstacles\\[0\\]"):
        parse_scenario({**good, "obstacles": [{"square": 1}]})
    with pytest.raises(SceneError, match="missing 'goal'"):
        parse_scenario({k: v for k, v in good.items() if k != "goal"})
    broken = tmp_path / "broken.yaml"
    broken.write_text("robot: [unclosed")
    with pytest.raises(SceneError, match="not valid YAML"):
        load_scenario(broken)
    with pytest.raises(SceneError, match="cannot read"):
        load_scenario(tmp_path / "missing.yaml")


def test_joint_limits_are_parsed_one_per_joint():
    robot = {"link_lengths": [1, 1, 0.5], "joint_limits": [[-2.8, 2.8], None, [0, 1.5]]}
    arm = parse_scenario({"robot": robot, "start": [0, 0.2, 1], "goal": [1, 1]}).scene.arm
    assert arm.joint_limits == ((-2.8, 2.8), None, (0.0, 1.5))
    assert list(arm.limited) == [True, False, True]
    assert arm.outside_limits([3.0, 9.0, -0.1]) == [0, 2] and arm.outside_limits([0, 9.0, 1.5]) == []
    for absent in ({}, {"joint_limits": None}):
        arm = parse_scenario({"robot": {"link_lengths": [1, 1], **absent}, "start": [0, 0], "goal": [1, 1]}).scene.arm
        assert arm.joint_limits == (None, None)


@pytest.mark.parametrize("limits, message", [
    ([[-1, 1]], "joint_limits has 1 entries but there are 2 joints"),
    ([[-1, 1], None, None], "3 entries"),
    ([], "one entry per joint"),
    ({"joint1": [-1, 1]}, "one entry per joint"),
    ([[-1, 1], 0.5], "'joint2' must be \\[lower, upper\\] or null"),
    ([[-1, 1], [1, 2, 3]], "'joint2' must be \\[lower, upper\\]"),
    ([[1, 1], None], "'joint1' need lower < upper"),
    ([[2, -2], None], "'joint1' need lower < upper"),
    ([[-math.inf, 1], None], "lower for 'joint1' must be finite"),
    ([[-1, math.nan], None], "upper for 'joint1' must be finite"),
    ([["a", 1], None], "must be a number"),
    ([[-1e6, 1e6], None], "beyond 100 rad"),
])
def test_bad_joint_limits_are_refused_naming_the_joint(limits, message):
    with pytest.raises(SceneError, match=message):
        parse_scenario({"robot": {"link_lengths": [1, 1], "joint_limits": limits}, "start": [0, 0], "goal": [1, 1]})


def test_bad_joint_limits_exit_2_from_the_cli(tmp_path):
    import subprocess
    import sys
    path = tmp_path / "bad_limits.yaml"
    path.write_text("robot: {link_lengths: [1, 1], joint_limits: [[0.5, -0.5], null]}\nstart: [0, 0]\ngoal: [1, 1]\n")
    done = subprocess.run([sys.executable, "-m", "fibration_ros.tools.cli", str(path)], capture_output=True, text=True,
                          timeout=60)
    assert done.returncode == 2 and done.stdout == ""
    assert done.stderr.count("\n") == 1 and "lower < upper" in done.stderr and "joint1" in done.stderr
