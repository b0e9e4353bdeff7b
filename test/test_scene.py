import math

import pytest

from fibration_ros.scene import (Arm, Query, SceneError, circle_obstacle, load_scenario, parse_scenario,
                                 polygon_obstacle)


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
