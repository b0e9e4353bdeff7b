"""The scenario keys ``occupancy`` and ``unknown_space`` (a map_server map relative to the scenario,
or the message's fields inline) and ``fibration-plan`` on them (its ``main``, in this process:
test_cli.py runs it as a process): the config examples' answers, the model override, warnings,
and bad input refused with one line."""
import json
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
import yaml

from fibration_ros.core.occupancy_grid import UnknownSpace
from fibration_ros.core.scenario_file import load_scenario, parse_scenario
from fibration_ros.core.scene import SceneError
from fibration_ros.tools.cli import main

from repo_paths import CONFIG
BASE = {"robot": {"link_lengths": [1.0, 0.8, 0.6], "link_radius": 0.02}, "start": [0.0, 0.5, 0.5], "goal": [1.5, 0.5]}


@pytest.fixture
def run(capsys):
    def run(*args):
        code = main([str(a) for a in args])
        out, err = capsys.readouterr()
        return SimpleNamespace(returncode=code, stdout=out, stderr=err)
    return run


def test_the_inline_form_takes_the_messages_fields_and_the_thresholds():
    data = [0, 100, -1, 40, 70, 20]
    scenario = parse_scenario({**BASE, "occupancy": {"resolution": 0.5, "origin": [-1.0, -0.5, 0.0], "width": 3,
                                                     "height": 2, "data": data, "occupied_threshold": 70,
                                                     "free_threshold": 20},
                               "unknown_space": "obstacle"})
    occupancy = scenario.occupancy
    assert occupancy.unknown_space is UnknownSpace.OBSTACLE and occupancy.source == "inline"
    assert occupancy.grid.data.tolist() == [[0, 100, -1], [40, 70, 20]]
    cells = occupancy.cells()
    assert cells.occupied.tolist() == [[False, True, False], [False, True, False]]
    assert cells.unknown.tolist() == [[False, False, True], [True, False, False]]
    assert parse_scenario(BASE).occupancy is None


def test_the_map_is_found_beside_the_scenario(tmp_path):
    (tmp_path / "maps").mkdir()
    for name in ("occupancy_gated_map.yaml", "occupancy_gated_map.pgm"):
        (tmp_path / "maps" / name).write_bytes((CONFIG / name).read_bytes())
    (tmp_path / "scene.yaml").write_text(yaml.safe_dump({**BASE, "occupancy": {"map": "maps/occupancy_gated_map.yaml"}}))
    scenario = load_scenario(tmp_path / "scene.yaml")
    assert scenario.occupancy.unknown_space is UnknownSpace.TWO_SIDED
    assert scenario.occupancy.source == str(tmp_path / "maps" / "occupancy_gated_map.yaml")
    assert scenario.occupancy.grid == load_scenario(CONFIG / "occupancy_gated.yaml").occupancy.grid


@pytest.mark.parametrize("keys, message", [
    ({"unknown_space": "free"}, "has no 'occupancy'"),
    ({"occupancy": [1, 2]}, "occupancy must be a mapping"),
    ({"occupancy": {"map": "x.yaml", "resolution": 0.1}}, "both 'map' and the inline fields"),
    ({"occupancy": {"resolution": 0.1, "origin": [0, 0, 0], "width": 1}}, r"missing \['height', 'data'\]"),
    ({"occupancy": {"map": "x.yaml", "colour": 1}}, r"unknown keys \['colour'\]"),
    ({"occupancy": {"map": "nowhere.yaml"}}, "cannot read map"),
    ({"occupancy": {"resolution": 0.1, "origin": [0, 0, 0], "width": 2, "height": 2, "data": [0, 0, 0]}},
     "has 3 values but width x height is 2 x 2 = 4"),
    ({"occupancy": {"resolution": 0.1, "origin": [0, 0, 0], "width": 1, "height": 1, "data": [0]},
      "unknown_space": "lethal"}, "unknown_space must be one of"),
    ({"occupancy": {"resolution": 0.1, "origin": [0, 0, 0], "width": 1, "height": 1, "data": [0],
                    "free_threshold": 80}}, "free_threshold < occupied_threshold"),
])
def test_bad_keys_are_refused_naming_them(keys, message):
    with pytest.raises(SceneError, match=message):
        parse_scenario({**BASE, **keys}, str(CONFIG / "scene.yaml"))


@pytest.mark.parametrize("name, status, reason", [("occupancy_clear", "feasible", None),
                                                  ("occupancy_walled", "infeasible", "goal_region_disconnected"),
                                                  ("occupancy_gated", "unknown", "depends_on_unknown_space")])
def test_fibration_plan_answers_the_config_examples(run, name, status, reason):
    done = run(CONFIG / f"{name}.yaml", "--json")
    assert done.returncode == 0, done.stderr
    answer = json.loads(done.stdout)
    assert answer["status"] == status, answer["message"]
    space = answer["stats"]["unknown_space"]
    assert space["model"] == "two_sided" and space["warnings"] == []
    if status == "infeasible":
        assert answer["certificate"]["reason"] == reason and answer["certificate"]["holds_for"] == "any"
    if status == "unknown":
        assert answer["unknown"]["reason"] == reason
        assert space["crossed"]["cells"] > 0 and len(space["crossed"]["bounds"]) == 4
        assert np.asarray(space["motion"]["positions"]).shape[1] == 3


def test_the_command_line_overrides_the_model_and_warns_on_stderr(run, tmp_path):
    answer = json.loads(run(CONFIG / "occupancy_gated.yaml", "--json", "--unknown-space", "free").stdout)
    assert answer["status"] == "feasible" and answer["stats"]["unknown_space"]["holds_for"] == "free"
    for name in ("occupancy_gated.yaml", "occupancy_gated_map.pgm"):
        (tmp_path / name).write_bytes((CONFIG / name).read_bytes())
    (tmp_path / "occupancy_gated_map.yaml").write_text(
        (CONFIG / "occupancy_gated_map.yaml").read_text().replace("free_thresh: 0.196", "free_thresh: 0.25"))
    done = run(tmp_path / "occupancy_gated.yaml", "--json")
    assert done.returncode == 0 and "warning" in done.stderr and "free_thresh 0.25" in done.stderr
    assert json.loads(done.stdout)["stats"]["unknown_space"]["warnings"]


def test_bad_occupancy_input_exits_2_with_one_line(run, tmp_path):
    (tmp_path / "scene.yaml").write_text(yaml.safe_dump({**BASE, "occupancy": {"map": "gone.yaml"}}))
    for args in [(tmp_path / "scene.yaml",), (CONFIG / "paper_3r_scenario.yaml", "--unknown-space", "free")]:
        done = run(*args)
        assert done.returncode == 2 and done.stdout == "" and len(done.stderr.strip().splitlines()) == 1, done.stderr
