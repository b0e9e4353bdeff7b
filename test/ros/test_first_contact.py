"""A user's first contact: an empty kernel cache, a fresh install, a first start.

numba keeps the search's compiled kernels on disk; every new install location starts without
them, and compiling takes seconds. These tests start from an empty cache (``NUMBA_CACHE_DIR``
set to a new directory, or a fresh copy of the package) and check that the preparation is never
charged to a plan: the colcon-installed node's first ~/plan on every shipped config, the CLI's
first plan, a process with no writable cache, and a platform without numba all answer feasible.
"""
from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from ros_harness.node_process import JOINTS_5R, installed_config
from ros_harness.planner_io import PlannerIO
from oracles.independent_checker import check_trajectory

from fibration_ros.core.scenario_file import load_scenario
from repo_paths import REPO, SCENARIOS



def plan_cli(*args, env=None, python_args=()):
    """``fibration-plan`` in a new process; (its JSON answer, its stderr)."""
    done = subprocess.run([sys.executable, *python_args, "-m", "fibration_ros.tools.cli", *map(str, args), "--json"],
                          capture_output=True, text=True, timeout=300, env=env)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout), done.stderr


def fresh_cache_env(tmp_path: Path, **more) -> dict:
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "numba_cache"), **more)
    return env


def test_the_cli_prepares_before_its_clock_and_caches_for_the_next_process(tmp_path):
    env = fresh_cache_env(tmp_path)
    first, _ = plan_cli(SCENARIOS / "paper_3r.yaml", env=env)
    assert first["status"] == "feasible"
    assert first["stats"]["search_kernels"].startswith("search kernels compiled and cached in "
                                                       + str(tmp_path / "numba_cache"))
    # the compilation is reported apart from the plan's own total
    assert first["stats"]["time_s"]["prepare"] > 0 and first["stats"]["time_s"]["total"] > 0
    second, _ = plan_cli(SCENARIOS / "paper_3r.yaml", env=env)
    assert second["status"] == "feasible"
    assert second["stats"]["search_kernels"].startswith("search kernels loaded in ")


def test_the_cache_lives_beside_a_writable_install_and_a_changed_source_is_compiled_anew(tmp_path):
    """A copy of the package stands for a fresh install location: its kernels are cached in its
    own __pycache__, and once the kernel's source changes (an upgrade) they compile again."""
    site = tmp_path / "site"
    shutil.copytree(REPO / "fibration_ros", site / "fibration_ros",
                    ignore=shutil.ignore_patterns("__pycache__"))
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    env["PYTHONPATH"] = str(site)
    kernel = site / "fibration_ros" / "search" / "clearance_kernel.py"
    where = str(site / "fibration_ros" / "search" / "__pycache__")

    def kernels():
        answer, _ = plan_cli(SCENARIOS / "paper_3r.yaml", env=env, python_args=("-P",))
        assert answer["status"] == "feasible"
        return answer["stats"]["search_kernels"]

    assert kernels().startswith(f"search kernels compiled and cached in {where}")
    assert kernels().startswith(f"search kernels loaded in {where}")
    kernel.write_text(kernel.read_text().replace("_STACK = 256", "_STACK = 255"))
    assert kernels().startswith(f"search kernels compiled and cached in {where}")


def test_with_no_writable_cache_every_process_compiles_and_still_plans(tmp_path):
    blocked = tmp_path / "a_file"
    blocked.write_text("")
    # numba's only locator is the user-provided directory, which cannot be created
    env = fresh_cache_env(tmp_path, NUMBA_CACHE_LOCATOR_CLASSES="UserProvidedCacheLocator")
    env["NUMBA_CACHE_DIR"] = str(blocked / "cache")
    answer, _ = plan_cli(SCENARIOS / "paper_3r.yaml", env=env)
    assert answer["status"] == "feasible"
    assert answer["stats"]["search_kernels"].startswith("search kernels compiled, not cached")


def test_without_numba_the_planner_answers_with_the_reference_checker_and_says_so_once(tmp_path):
    blocker = tmp_path / "no_numba"
    blocker.mkdir()
    # a platform without a numba wheel: its import fails
    (blocker / "numba.py").write_text("raise ImportError('numba is not installed here')\n")
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(blocker), str(REPO)]))
    for name, expected in [("paper_3r.yaml", "feasible"), ("paper_5r.yaml", "feasible"),
                           ("caged_base_5r.yaml", "infeasible")]:
        answer, stderr = plan_cli(SCENARIOS / name, env=env)
        assert answer["status"] == expected, (name, answer["message"])
        assert answer["stats"]["search_kernels"].startswith("search checks: numpy reference checker")
        assert stderr.count("numba is unavailable") == 1, stderr
        if expected == "feasible":
            scenario = load_scenario(SCENARIOS / name)
            report = check_trajectory(scenario.scene, scenario.query,
                                      np.array(answer["trajectory"]["positions"]))
            assert report.ok, report.detail


# --------------------------------------------------------------------------- the node

SHIPPED = [("paper_5r.yaml", "paper_5r.yaml", JOINTS_5R),
           ("paper_3r.yaml", "paper_3r.yaml", ["joint1", "joint2", "joint3"]),
           ("planar_5r_urdf.yaml", "paper_5r.yaml", JOINTS_5R)]


@pytest.mark.parametrize("config, scenario, joints", SHIPPED, ids=[s[0] for s in SHIPPED])
def test_a_fresh_node_answers_its_first_plan_feasible(config, scenario, joints, start_node,
                                                     ros_install, probe, tmp_path):
    """Empty cache, the installed node: ~/plan appears once the kernels are prepared, and the
    first call (as soon as the joint state is in) is planned within planning_timeout."""
    name = "first_" + config.split(".")[0]
    io = PlannerIO(probe, joints, node="/" + name)
    io.start = [float(v) for v in load_scenario(SCENARIOS / scenario).query.start]
    node = start_node(installed_config(ros_install, config), node_name=name,
                      extra_env={"NUMBA_CACHE_DIR": str(tmp_path / "numba_cache")})
    try:
        check_first_plan(io, node, name)
    finally:
        io.start = None   # its joint state stream stops: the next node shares the topic
        node.stop()


def check_first_plan(io: PlannerIO, node, name: str) -> None:
    io.inputs(lambda v: v["start"] == str(io.start), timeout=30.0)
    response = io.plan()
    assert response.success, response.message
    assert response.message.startswith("feasible"), response.message
    log = node.output()
    assert "preparing the planning process" in log
    assert "planning process ready after" in log and "compiled and cached in" in log, log
    # the diagnostics say how the planner was prepared
    planning = io.diagnostics.wait_for(lambda a: any(s.name == f"{name}: planning" for s in a.status),
                                       10.0, after=io.diagnostics.mark())
    status = next(s for s in planning.status if s.name == f"{name}: planning")
    planner = {kv.key: kv.value for kv in status.values}["planner"]
    assert planner.startswith("ready (search kernels compiled and cached"), planner


# --------------------------------------------------------------------------- the planning process

def paper_3r_request(seconds: float):
    from fibration_ros.planner import Resolution
    from fibration_ros.planner.deadline import Budget
    from fibration_ros.planner.plan_request import PlanRequest

    scenario = load_scenario(SCENARIOS / "paper_3r.yaml")
    return PlanRequest(scenario.scene, Resolution(), scenario.query, 1.0, budget=Budget.starting_now(seconds))


def test_a_call_after_the_kernels_compile_gets_its_whole_budget(tmp_path, monkeypatch):
    """The child compiles for seconds; waiting for it is charged to no call (``wait_ready``
    says how long it took), a call with half a second of budget that follows is planned, and
    the compilation is kept for the child that replaces this one."""
    from fibration_ros.planner.planning_process import PlanningProcess

    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "numba_cache"))
    process = PlanningProcess()
    try:
        waited = process.wait_ready()
        assert waited >= process.prepare_seconds > 0
        assert process.preparation.startswith("search kernels compiled and cached")
        request = paper_3r_request(0.5)
        answer = process.call("plan", request, wall_deadline=request.budget.wall_deadline)
        assert answer.result.message.startswith("feasible"), answer.result.message
        # a new child (as after a kill) loads what the first one compiled
        process.discard()
        process.wait_ready()
        request = paper_3r_request(0.5)
        answer = process.call("plan", request, wall_deadline=request.budget.wall_deadline)
        assert answer.result.message.startswith("feasible")
        assert process.preparation.startswith("search kernels loaded")
    finally:
        process.close()
        process.discard()
