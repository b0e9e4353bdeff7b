"""Answers that never go stale and mistakes that speak up, over real DDS: the latched
~/infeasibility status after a feasible plan, a refused goal named in the next answer, and
start-up overrides that match no parameter."""
from __future__ import annotations

import subprocess
import time

from ros_harness.node_process import installed_config, node_executable

from ros_harness.planner_io import PlannerIO, diagnostic_values
from diagnostic_msgs.msg import DiagnosticStatus
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

JOINTS = ["joint1", "joint2", "joint3"]


def test_a_late_subscriber_reads_the_current_status_after_a_feasible_plan(io, probe):
    # an unknown first (no joint state would do, but the io has one: a refused plan request
    # is not needed), then a feasible plan
    response = io.plan()
    assert response.success, response.message
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
    late = probe.subscribe(DiagnosticStatus, io.name("infeasibility"), latched)
    status = late.wait_for()
    assert status.level == DiagnosticStatus.OK, status.message
    assert diagnostic_values(status)["status"] == "feasible"
    assert status.message.startswith("feasible")


def test_an_unknown_answer_is_replaced_by_the_next_feasible_one(io, paper):
    io.set_goal(3.0, 1.0)  # beyond reach
    io.inputs(lambda v: v["goal"] == "[3.0, 1.0]")
    mark = io.infeasibility.mark()
    assert io.plan().message.startswith("infeasible")
    assert io.infeasibility.wait_for(after=mark).level == DiagnosticStatus.ERROR
    io.set_goal(*paper.query.goal)
    io.inputs(lambda v: v["goal"] == str(list(paper.query.goal)))
    mark = io.infeasibility.mark()
    assert io.plan().success
    assert io.infeasibility.wait_for(after=mark).level == DiagnosticStatus.OK


def test_a_refused_goal_is_named_in_the_next_answer(io, paper):
    gx, gy = paper.query.goal
    io.set_goal(1.0, 1.0, frame="map")
    io.inputs(lambda v: "frame 'map'" in v["problems"])
    response = io.plan()
    assert response.success  # for the previous goal, and it says so
    assert f"planned for goal [{gx:g}, {gy:g}], the previous one" in response.message
    assert "the newest ~/goal message was refused" in response.message
    assert "frame 'map'" in response.message
    io.set_goal(gx, gy)  # accepted: the note goes
    io.inputs(lambda v: "goal" not in v["problems"])
    response = io.plan()
    assert f"planned for goal [{gx:g}, {gy:g}]" in response.message
    assert "refused" not in response.message


def test_a_misspelt_override_is_warned_about_with_the_closest_name(start_node, ros_install,
                                                                   probe):
    node = start_node(installed_config(ros_install, "paper_3r.yaml"), node_name="misspelt",
                      planing_timeout=3.0)
    io = PlannerIO(probe, JOINTS, node="/misspelt")
    io.inputs(lambda v: True)  # up and publishing
    deadline = time.monotonic() + 10.0
    while "planing_timeout" not in node.output() and time.monotonic() < deadline:
        time.sleep(0.1)
    lines = [line for line in node.output().splitlines() if "planing_timeout" in line]
    assert len(lines) == 1, lines  # once
    assert "WARN" in lines[0] and "[misspelt]" in lines[0]
    assert "did you mean 'planning_timeout'" in lines[0]


def test_a_misspelt_key_that_breaks_validation_is_named_in_the_error(ros_install, domain_id,
                                                                     tmp_path):
    params = tmp_path / "params.yaml"
    params.write_text("/**:\n  ros__parameters:\n    link_length: [1.0, 1.0, 0.6]\n"
                      "    joint_names: [a, b, c]\n")
    run = subprocess.run([str(node_executable()), "--ros-args", "--params-file", str(params),
                          "-r", "__node:=my_planner"], capture_output=True, text=True,
                         timeout=60, env=dict(ros_install.env, ROS_DOMAIN_ID=str(domain_id)))
    assert run.returncode == 2
    lines = [line for line in run.stderr.splitlines() if line.strip()]
    assert len(lines) == 1, run.stderr
    assert lines[0].startswith("my_planner: invalid parameters: joint_names has 3 entries")
    assert "'link_length' is not a parameter of this node (did you mean 'link_lengths'?)" \
        in lines[0]
