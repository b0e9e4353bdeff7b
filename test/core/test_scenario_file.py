"""The scenario file says what it means: every key of the file, of its robot, of an obstacle
entry, of a circle and of a pose goal is known or refused, naming the key and the file and the
known key closest to it; the node's obstacles_file is held to the same rule, and refuses the
occupancy keys it does not read (never planned as if the map were empty)."""
from __future__ import annotations

import subprocess
import sys

import pytest
import yaml

from fibration_ros.core.scenario_file import load_scenario, parse_scenario
from fibration_ros.core.scene import SceneError
from fibration_ros.ros.obstacles_file import ObstaclesFileError, load_static_obstacles

from repo_paths import CONFIG, SCENARIOS, SHARED, TARGETS, TEST

PAPER_3R = SCENARIOS / "paper_3r.yaml"


def _paper_3r() -> dict:
    return yaml.safe_load(PAPER_3R.read_text())


def test_every_shipped_scenario_uses_known_keys_only():
    maps = [path for path in sorted((SHARED / "maps").glob("occ_*.yaml")) if not path.stem.endswith("_map")]
    files = [*sorted(SCENARIOS.glob("*.yaml")), *sorted(TARGETS.glob("*.yaml")), *maps,
             *sorted((SHARED / "adversarial").glob("*.yaml")), *sorted((TEST / "benchmarks" / "scenes").glob("*.yaml")),
             *sorted(CONFIG.glob("*_scenario.yaml"))]
    assert len(files) > 20
    for path in files:
        load_scenario(path)


def _misspelt_obstacles(path):
    """``path`` holding the shared paper_3r with its ``obstacles`` key spelt ``obstacle``."""
    data = _paper_3r()
    data["obstacle"] = data.pop("obstacles")
    path.write_text(yaml.safe_dump(data))
    return path


def test_the_misspelt_obstacles_key_is_refused_with_a_suggestion(tmp_path):
    path = _misspelt_obstacles(tmp_path / "paper_3r_typo.yaml")
    with pytest.raises(SceneError, match=r"unknown key 'obstacle' in .*paper_3r_typo.yaml "
                                         r"\(did you mean 'obstacles'\?\)"):
        load_scenario(path)
    done = subprocess.run([sys.executable, "-m", "fibration_ros.tools.cli", str(path), "--json"],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 2 and done.stdout == ""
    assert done.stderr.count("\n") == 1 and "did you mean 'obstacles'?" in done.stderr
    assert str(path) in done.stderr


def _set(path: tuple, value):
    def change(data: dict) -> None:
        *parents, key = path
        for part in parents:
            data = data[part]
        data[key] = value
    return change


@pytest.mark.parametrize("change, where, suggestion", [
    (_set(("goal_tolerence",), 0.05), "in scene.yaml", "goal_tolerance"),
    (_set(("robot", "link_radii"), 0.05), "in robot of scene.yaml", "link_radius"),
    (_set(("robot", "joint_limit"), None), "in robot of scene.yaml", "joint_limits"),
    (_set(("obstacles", 0, "nme"), "post"), r"in obstacles\[0\] of scene.yaml", "name"),
    (_set(("obstacles", 1, "hole"), []), r"in obstacles\[1\] of scene.yaml", "holes"),
    (_set(("obstacles", 0, "circle", "centre"), [0, 0]), r"in the circle of obstacles\[0\] of scene.yaml",
     "center"),
    (_set(("goal",), {"x": 1.0, "y": 0.5, "thetta": 0.3}), "in the pose goal of scene.yaml", "theta"),
    (_set(("ocupancy",), {"map": "m.yaml"}), "in scene.yaml", "occupancy"),
])
def test_a_misspelt_key_anywhere_is_named_with_the_closest_known_key(change, where, suggestion):
    data = _paper_3r()
    data["obstacles"][1] = {"polygon": [[3, 3], [4, 3], [4, 4]], "name": "far"}   # a polygon, for its holes
    change(data)
    with pytest.raises(SceneError, match=rf"unknown key '\w+' {where} \(did you mean '{suggestion}'\?\)"):
        parse_scenario(data, "scene.yaml")


def test_a_key_like_no_known_one_is_refused_without_a_guess():
    with pytest.raises(SceneError, match=r"unknown key 'zzz' in the scenario; the keys there are name, "):
        parse_scenario({**_paper_3r(), "zzz": 1})
    with pytest.raises(SceneError, match=r"unknown key '7' in the scenario"):
        parse_scenario({**_paper_3r(), 7: 1})


def test_an_entry_is_a_circle_or_a_polygon_and_holes_belong_to_a_polygon():
    circle = {"circle": {"center": [3, 3], "radius": 0.2}}
    with pytest.raises(SceneError, match="either a 'circle' or a 'polygon', not both"):
        parse_scenario({**_paper_3r(), "obstacles": [{**circle, "polygon": [[0, 2], [1, 2], [1, 3]]}]})
    with pytest.raises(SceneError, match="'holes' belong to a polygon"):
        parse_scenario({**_paper_3r(), "obstacles": [{**circle, "holes": []}]})


def test_a_misspelt_occupancy_key_is_refused_with_a_suggestion():
    data = {**_paper_3r(), "occupancy": {"map": "m.yaml", "ocupied_threshold": 60}}
    with pytest.raises(SceneError, match=r"occupancy of scene.yaml has unknown keys \['ocupied_threshold'\] "
                                         r"\(did you mean 'occupied_threshold'\?\)"):
        parse_scenario(data, "scene.yaml")


def test_the_obstacles_file_is_held_to_the_same_keys(tmp_path):
    path = _misspelt_obstacles(tmp_path / "typo.yaml")
    with pytest.raises(ObstaclesFileError, match=rf"obstacles_file {path}: unknown key 'obstacle' in the file "
                                                 r"\(did you mean 'obstacles'\?\)"):
        load_static_obstacles(str(path), 1 << 20, 4096)
    data = _paper_3r()
    data["obstacles"][0]["circle"]["radious"] = 1.0
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(ObstaclesFileError, match=r"unknown key 'radious' .*did you mean 'radius'"):
        load_static_obstacles(str(path), 1 << 20, 4096)
    path.write_text(yaml.safe_dump({**_paper_3r(), "occupancy": {"map": "m.yaml"}}))
    with pytest.raises(ObstaclesFileError, match="'occupancy' in the file: the node reads only the file's "
                                                 "obstacles, not an occupancy grid"):
        load_static_obstacles(str(path), 1 << 20, 4096)
    path.write_text(yaml.safe_dump(_paper_3r()))
    assert len(load_static_obstacles(str(path), 1 << 20, 4096)) == len(_paper_3r()["obstacles"])
