"""Under ``use_sim_time:=true`` a simulator may start paused: ~/plan is offered, and plans,
before /clock ever ticks (the node's own timers run on the steady clock)."""
from __future__ import annotations

from ros_harness.node_process import installed_config
from ros_harness.planner_io import PlannerIO


def test_plan_is_offered_and_plans_before_the_clock_ticks(start_node, ros_install, probe, paper):
    start_node(installed_config(ros_install, "paper_3r.yaml"), node_name="simulated", use_sim_time=True)
    assert probe.node.count_publishers("/clock") == 0
    io = PlannerIO(probe, ["joint1", "joint2", "joint3"], node="/simulated", markers=False)
    io.set_start(paper.query.start)   # the node reports it on /diagnostics, on its steady timer
    response = io.plan()
    assert response.success and response.message.startswith("feasible"), response.message
    try:
        io.trajectories.wait_for(timeout=5.0)
    finally:
        io.start = None   # the next modules' nodes share joint_states
