"""An outcome and its messages (ros/outcome.outcome_messages), without DDS: the ~/plan response,
the ~/infeasibility status, the trajectory and the log line of a feasible, an infeasible, a busy
and a kept answer, each saying which inputs it is for; and the one vocabulary of reasons."""
from __future__ import annotations

import numpy as np
from diagnostic_msgs.msg import DiagnosticStatus
from rclpy.parameter import Parameter

from fibration_ros.core.result import Certificate, PlanResult, Reason, Status, Trajectory
from fibration_ros.planner.recheck import Recheck, Verdict
from fibration_ros.ros import node_outcomes
from fibration_ros.ros.input_state import InputState
from fibration_ros.ros.outcome import Outcome, outcome_messages
from fibration_ros.ros.parameters import PARAMETERS
from fibration_ros.ros.settings import settings_from_parameters

NAMES = ("joint1", "joint2", "joint3", "joint4", "joint5")


def snapshot(goal=(-2.2, -1.6)):
    """The inputs of a node on its default parameters, with a start and a goal."""
    values = {spec.name: None if isinstance(spec.default, Parameter.Type) else spec.default for spec in PARAMETERS}
    state = InputState(settings_from_parameters(values))
    state.set_start((0.5, 0.6, 0.5, 0.4, 0.2), [])
    state.set_goal(goal)
    return state.snapshot()


def values(status: DiagnosticStatus) -> dict:
    return {kv.key: kv.value for kv in status.values}


def test_a_feasible_answer_sends_its_trajectory_and_says_which_inputs_it_is_for():
    positions = np.linspace((0.5, 0.6, 0.5, 0.4, 0.2), (0.6, 0.7, 0.5, 0.4, 0.2), 5)
    result = PlanResult(Status.FEASIBLE, NAMES, trajectory=Trajectory.timed(NAMES, positions, 1.0),
                        message="feasible: verified trajectory")
    inputs = snapshot()
    messages = outcome_messages(Outcome.of_result(result, inputs.goal, inputs.settings.resolution), inputs, "planner")
    assert messages.success and messages.log_level == "info"
    assert list(messages.trajectory.joint_names) == list(NAMES)
    np.testing.assert_allclose(messages.trajectory.points[-1].positions, positions[-1])
    assert messages.response.startswith("feasible: verified trajectory; planned for goal [-2.2, -1.6], the newest "
                                        "goal when this call came (goal 1, from ~/goal)")
    assert messages.response.endswith("[obstacles revision 0, stamp none]")
    assert messages.status.level == DiagnosticStatus.OK and messages.status.name == "planner: planning"
    assert values(messages.status)["start"] == "[0.5, 0.6, 0.5, 0.4, 0.2]"


def test_an_infeasible_answer_carries_its_certificate_and_no_trajectory():
    certificate = Certificate(3, Reason.GOAL_OUT_OF_STAGE_REACH, {"distance": 0.4}, "too far at stage 3")
    result = PlanResult(Status.INFEASIBLE, NAMES, certificate=certificate, message="infeasible: too far")
    inputs = snapshot()
    messages = outcome_messages(Outcome.of_result(result, inputs.goal, inputs.settings.resolution), inputs, "planner")
    assert not messages.success and messages.trajectory is None and messages.log_level == "warning"
    assert messages.status.level == DiagnosticStatus.ERROR
    status = values(messages.status)
    assert (status["reason"], status["stage"], status["distance"]) == ("goal_out_of_stage_reach", "3", "0.4")


def test_busy_is_no_planning_status_and_a_kept_trajectory_sends_none():
    inputs = snapshot()
    busy = node_outcomes.busy(inputs, "16 other plan requests are already waiting")
    assert not busy.is_planning_status
    assert outcome_messages(busy, inputs, "planner").response.startswith("unknown: busy: 16 other")
    kept = node_outcomes.trajectory_kept(inputs, Recheck(Verdict.KEPT, rejoined_at=(0.5, 0.6, 0.5, 0.4, 0.2)))
    messages = outcome_messages(kept, inputs, "planner")
    assert kept.is_planning_status and messages.trajectory is None
    assert values(messages.status)["trajectory"] == "kept" and values(messages.status)["reason"] == "trajectory_kept"


def test_the_node_speaks_the_core_s_vocabulary_with_its_words_unchanged():
    node_reasons = {"no_joint_state", "no_goal", "busy", "planner_error", "trajectory_kept", "trajectory_invalidated"}
    assert node_reasons <= {reason.value for reason in Reason}
    assert not any(Reason(word).is_proof for word in node_reasons)
    assert Reason.GOAL_OUT_OF_STAGE_REACH.is_proof and not Reason.TIMEOUT.is_proof
