"""Parameters over real DDS: descriptors with ranges, bad values refused with a reason while
the node keeps its last good settings, good values used by the next plan; and an infeasible
scenario whose proof comes from a later stage."""
from __future__ import annotations

import pytest
from ros_harness.planner_io import PlannerIO, diagnostic_values
from diagnostic_msgs.msg import DiagnosticStatus
from rcl_interfaces.srv import (DescribeParameters, GetParameters, SetParameters,
                                SetParametersAtomically)
from rclpy.parameter import Parameter, parameter_value_to_python

from fibration_ros.core.kinematics import joint_positions
from fibration_ros.core.scenario_file import load_scenario

JOINTS = ["joint1", "joint2", "joint3"]


def set_parameters(io, **values):
    request = SetParameters.Request(
        parameters=[Parameter(k, value=v).to_parameter_msg() for k, v in values.items()])
    return io.probe.call(SetParameters, io.name("set_parameters"), request).results


def get_parameter(io, name):
    response = io.probe.call(GetParameters, io.name("get_parameters"),
                             GetParameters.Request(names=[name]))
    return parameter_value_to_python(response.values[0])


@pytest.mark.parametrize("name, value, reason", [
    ("link_lengths", [1.0, -1.0, 0.6], "link_lengths[1] must be positive"),
    ("link_lengths", [1.0, 1.0], "joint_names has 3 entries but there are 2 links"),
    ("joint_names", ["a", "a", "b"], "distinct"),
    ("base_grid", 8, "out of range"),
    ("lattice_cell", 0.0001, "out of range"),
    ("goal", [1.0], "goal must be [x, y]"),
    ("goal_tolerance", 2.0, "out of range"),
    ("obstacles_file", "/nonexistent/obstacles.yaml", "cannot read"),
    ("obstacles_durability", "transient_local", "read-only"),
    ("base_frame", " ", "base_frame must not be empty"),
    ("link_radius", "thick", "Wrong parameter type"),
])
def test_bad_values_are_refused_with_a_reason(io, name, value, reason):
    before = get_parameter(io, name)
    (result,) = set_parameters(io, **{name: value})
    assert not result.successful
    assert reason in result.reason
    assert get_parameter(io, name) == before


def test_refused_values_leave_the_planner_working(io):
    set_parameters(io, link_lengths=[1.0, -1.0, 0.6])
    response = io.plan()
    assert response.success, response.message


def test_descriptors_declare_ranges(io):
    response = io.probe.call(DescribeParameters, io.name("describe_parameters"),
                             DescribeParameters.Request(names=["base_grid", "search_step",
                                                               "obstacles_durability"]))
    grid, step, durability = response.descriptors
    assert (grid.integer_range[0].from_value, grid.integer_range[0].to_value) == (32, 2048)
    assert step.floating_point_range[0].from_value == pytest.approx(0.005)
    assert durability.read_only


def test_a_good_goal_parameter_is_used_by_the_next_plan(io, paper):
    goal = [-1.2, -1.4]
    (result,) = set_parameters(io, goal=goal)
    assert result.successful, result.reason
    io.inputs(lambda v: v["goal"] == str(goal))
    mark = io.trajectories.mark()
    assert io.plan().success
    last = list(io.trajectories.wait_for(after=mark).points[-1].positions)
    tip = joint_positions(paper.scene.arm.link_lengths, last)[-1]
    assert ((tip[0] - goal[0]) ** 2 + (tip[1] - goal[1]) ** 2) ** 0.5 <= 0.02


def test_changing_the_arm_drops_the_old_joint_state(io):
    # one at a time, the new lengths and names contradict each other ...
    assert not any(r.successful for r in set_parameters(
        io, link_lengths=[1.0, 1.0], joint_names=["shoulder", "elbow"]))
    # ... together they are a new 2R arm, which joint1..joint3 do not describe
    request = SetParametersAtomically.Request(parameters=[
        Parameter("link_lengths", value=[1.0, 1.0]).to_parameter_msg(),
        Parameter("joint_names", value=["shoulder", "elbow"]).to_parameter_msg()])
    result = io.probe.call(SetParametersAtomically, io.name("set_parameters_atomically"),
                           request).result
    assert result.successful, result.reason
    response = io.plan()
    assert response.message.startswith("unknown") and "shoulder, elbow" in response.message


def test_a_later_stage_proves_the_caged_base_infeasible(start_node, probe, scenarios):
    caged = load_scenario(scenarios / "caged_base_5r.yaml")
    start_node(node_name="caged_planner", obstacles_file=str(scenarios / "caged_base_5r.yaml"),
               link_lengths=list(caged.scene.arm.link_lengths), goal=list(caged.query.goal))
    io = PlannerIO(probe, caged.scene.arm.joint_names, node="/caged_planner")
    io.set_start(caged.query.start)
    mark = io.infeasibility.mark()
    response = io.plan()
    assert not response.success and response.message.startswith("infeasible")
    status = io.infeasibility.wait_for(after=mark)
    values = diagnostic_values(status)
    assert status.level == DiagnosticStatus.ERROR
    assert status.name == "caged_planner: planning"
    assert values["reason"] == "goal_out_of_stage_reach"
    assert values["stage"] == "1"
    assert float(values["remaining_reach"]) == pytest.approx(2.8)
