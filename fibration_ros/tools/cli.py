"""``fibration-plan``: plan one scenario file from the command line.

Exit status 0 for every answer (feasible, infeasible or unknown), 2 with a one-line error for bad
input. With ``--json`` stdout holds exactly one JSON object.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import time
from dataclasses import replace

from fibration_ros.planner import FibrationPlanner, Resolution, prepare_search, search_preparation
from fibration_ros.planner.unknown_space import UnknownSpacePlanner
from fibration_ros.core.occupancy_grid import UnknownSpace
from fibration_ros.core.result import PlanResult, Status
from fibration_ros.core.scenario_file import load_scenario
from fibration_ros.core.scene import Query, SceneError
from fibration_ros.core.time_parameterization import DEFAULT_MAX_JOINT_ACCELERATION


class _OneLineErrors(argparse.ArgumentParser):
    """Bad arguments are bad input too: one line on stderr and exit 2, without the usage block."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _OneLineErrors(prog="fibration-plan",
                            description="Plan one scenario file: feasible, infeasible or unknown.")
    parser.add_argument("scenario", help="scenario YAML file, e.g. config/paper_5r_scenario.yaml "
                                         "(format: docs/scenario_format.md)")
    goals = parser.add_mutually_exclusive_group()
    goals.add_argument("--goal", nargs=2, type=float, metavar=("X", "Y"),
                       help="override the goal with a tip point (m)")
    goals.add_argument("--goal-pose", nargs=3, type=float, metavar=("X", "Y", "THETA"),
                       help="override the goal with a tip pose: tip at (X, Y) m, the last link's absolute angle THETA rad")
    goals.add_argument("--goal-joints", nargs="+", type=float, metavar="Q",
                       help="override the goal with a joint configuration (rad, one per joint)")
    parser.add_argument("--goal-tolerance", type=float, metavar="M",
                        help="tip distance (m) for point and pose goals (the scenario's, else 0.02)")
    parser.add_argument("--goal-orientation-tolerance", type=float, metavar="RAD",
                        help="last-link angle (rad) for pose goals (the scenario's, else 0.02)")
    parser.add_argument("--goal-joint-tolerance", type=float, metavar="RAD",
                        help="per joint (rad) for joint goals (the scenario's, else 0.01)")
    parser.add_argument("--start", nargs="+", type=float, metavar="Q", help="override the start angles")
    parser.add_argument("--unknown-space", choices=[model.value for model in UnknownSpace],
                        help="what an occupancy grid's unknown cells count as (the scenario's, else two_sided)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--plot", metavar="PNG", help="write a picture of the result (needs matplotlib)")
    parser.add_argument("--time-budget", type=float, default=2.0, help="seconds before 'unknown' (2)")
    parser.add_argument("--max-joint-velocity", type=_numbers, default=[1.0], metavar="V[,V..]",
                        help="rad/s for timing: one value, or one per joint, comma-separated (1)")
    parser.add_argument("--max-joint-acceleration", type=_numbers, default=None, metavar="A[,A..]",
                        help=f"rad/s^2 for timing: one value, or one per joint ({DEFAULT_MAX_JOINT_ACCELERATION:g})")
    parser.add_argument("--max-joint-jerk", type=_numbers, default=None, metavar="J[,J..]",
                        help="rad/s^3 for timing: one value, or one per joint (default: no jerk limit)")
    parser.add_argument("--seed", type=int, default=0,
                        help="seed of the search's random draws (0): the same scenario, options and "
                             "seed give the same answer and trajectory on every run that the wall "
                             "clock does not cut short at --time-budget")
    defaults = Resolution()
    parser.add_argument("--base-grid", type=int, default=defaults.base_grid)
    parser.add_argument("--lattice-cell", type=float, default=defaults.lattice_cell)
    parser.add_argument("--fiber-samples", type=int, default=defaults.fiber_samples)
    parser.add_argument("--search-step", type=float, default=defaults.search_step)
    return parser


def describe(result: PlanResult) -> str:
    lines = [result.message]
    times = result.stats.get("time_s", {})
    lines.append("time: " + ", ".join(f"{name} {seconds * 1e3:.1f} ms" for name, seconds in times.items()))
    lines.append(f"link collision checks: {result.stats.get('collision_checks', 0)} "
                 f"(a full T^n grid at the fiber resolution: {result.stats.get('full_grid_link_checks', 0):.3g})")
    if result.status is Status.FEASIBLE and result.trajectory is not None:
        final = ", ".join(f"{v:.3f}" for v in result.trajectory.positions[-1])
        lines.append(f"final joints: [{final}]")
    if result.certificate is not None:
        lines.append("certificate: " + json.dumps(result.certificate.to_dict()))
    if "search_kernels" in result.stats:
        lines.append(result.stats["search_kernels"])
    return "\n".join(lines)


def goal_dict(query: Query) -> dict:
    """The goal as the JSON answer states it: its kind and values."""
    if query.kind == "joints":
        return {"kind": "joints", "joints": list(query.goal_joints), "goal_joint_tolerance": query.goal_joint_tolerance}
    goal = {"kind": query.kind, "x": query.goal[0], "y": query.goal[1], "goal_tolerance": query.goal_tolerance}
    if query.kind == "pose":
        goal.update(theta=query.goal_theta, goal_orientation_tolerance=query.goal_orientation_tolerance)
    return goal


def _numbers(text: str) -> list[float]:
    try:
        return [float(part) for part in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected numbers separated by commas, got {text!r}") from None


def _per_joint(values, option: str, n: int):
    """A scalar, one value per joint, or None (the default); anything else is bad input."""
    if values is None:
        return None
    if len(values) not in (1, n):
        raise SceneError(f"{option} takes one value or one per joint ({n}), got {len(values)}")
    if not all(math.isfinite(v) and v > 0 for v in values):
        raise SceneError(f"{option} must be positive and finite, got {values}")
    return values[0] if len(values) == 1 else list(values)


def goal_query(query: Query, args) -> Query:
    """The scenario's query with the command line's start, goal (of any kind) and tolerances.
    A goal option replaces the scenario's goal with one of its kind; a tolerance option sets
    that tolerance (the scenario's, else the default, otherwise); a tolerance of a kind the goal
    is not is refused, as in a scenario file."""
    start = tuple(args.start) if args.start else query.start
    tolerance = query.goal_tolerance if args.goal_tolerance is None else args.goal_tolerance
    orientation = (query.goal_orientation_tolerance if args.goal_orientation_tolerance is None
                   else args.goal_orientation_tolerance)
    joint = query.goal_joint_tolerance if args.goal_joint_tolerance is None else args.goal_joint_tolerance
    if args.goal:
        kind = "point"
    elif args.goal_pose:
        kind = "pose"
    elif args.goal_joints:
        kind = "joints"
    else:
        kind = query.kind
    given = {"--goal-tolerance": args.goal_tolerance, "--goal-orientation-tolerance": args.goal_orientation_tolerance,
             "--goal-joint-tolerance": args.goal_joint_tolerance}
    applies = {"point": ("--goal-tolerance",), "pose": ("--goal-tolerance", "--goal-orientation-tolerance"),
               "joints": ("--goal-joint-tolerance",)}[kind]
    for option, value in given.items():
        if value is not None and option not in applies:
            raise SceneError(f"{option} does not apply to a {kind} goal")
    if kind == "joints":
        return Query.joints(start, args.goal_joints or query.goal_joints, joint)
    if kind == "pose":
        x, y, theta = args.goal_pose or (*query.goal, query.goal_theta)
        return Query.pose(start, x, y, theta, tolerance, orientation)
    return Query(start, tuple(args.goal) if args.goal else query.goal, tolerance)


def _planner(scenario, resolution: Resolution, unknown_space: str | None):
    """The scenario's planner: among its occupancy grid too, when it has one."""
    occupancy = scenario.occupancy
    if occupancy is None:
        if unknown_space is not None:
            raise SceneError("--unknown-space applies to a scenario with an occupancy grid")
        return FibrationPlanner(scenario.scene, resolution)
    return UnknownSpacePlanner(scenario.scene, occupancy.cells(), unknown_space or occupancy.unknown_space,
                               resolution)


def _plotted(scenario, planner, query: Query):
    """What the picture shows: the scenario (with every occupied and unknown cell as an obstacle
    when it has a grid) and the stages of the start."""
    if isinstance(planner, UnknownSpacePlanner):
        from fibration_ros.core.grid_obstacles import Side
        scenario = replace(scenario, scene=planner.model_scene(UnknownSpace.OBSTACLE, Side.OUTER))
        planner = planner.planner(UnknownSpace.FREE)
    return scenario, planner.stage_workspaces(query.start)


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    # the kernels first, outside the plan's clock and budget (seconds on a first run, when
    # they compile): the answer then comes within --time-budget plus the grace the README states
    prepare_seconds = prepare_search()
    began = time.perf_counter()
    try:
        scenario = load_scenario(args.scenario)
        loaded = time.perf_counter() - began   # its occupancy map read too
        query = goal_query(scenario.query, args)
        query.check_against(scenario.scene.arm)
        resolution = replace(Resolution(), base_grid=args.base_grid, lattice_cell=args.lattice_cell,
                             fiber_samples=args.fiber_samples, search_step=args.search_step)
        planner = _planner(scenario, resolution, args.unknown_space)
        result = planner.plan(query, time_budget=args.time_budget,
                              max_joint_velocity=_per_joint(args.max_joint_velocity, "--max-joint-velocity",
                                                            scenario.scene.arm.n),
                              max_joint_acceleration=_per_joint(args.max_joint_acceleration,
                                                                "--max-joint-acceleration", scenario.scene.arm.n),
                              max_joint_jerk=_per_joint(args.max_joint_jerk, "--max-joint-jerk", scenario.scene.arm.n),
                              seed=args.seed)
    except SceneError as error:
        print(f"fibration-plan: error: {error}", file=sys.stderr)
        return 2
    total = time.perf_counter() - began   # loading the scenario included
    times = result.stats.setdefault("time_s", {})
    # the steps of the plan, its loading, and building the planner ("setup"), add up to the total
    times["setup"] = max(0.0, total - times.get("total", 0.0) - loaded)
    times["total"], times["load"] = total, loaded
    result.stats["time_s"]["prepare"] = prepare_seconds
    result.stats["search_kernels"] = search_preparation()
    if scenario.occupancy is not None:
        result.stats.setdefault("unknown_space", {})["warnings"] = list(scenario.occupancy.warnings)
        for warning in scenario.occupancy.warnings:
            print(f"fibration-plan: warning: {warning}", file=sys.stderr)
    if args.plot:
        from fibration_ros.tools.plotting import plot_result  # matplotlib is an optional extra
        plotted, stages = _plotted(scenario, planner, query)
        plot_result(plotted, result, stages, args.plot)
    if args.json:
        print(json.dumps({**result.to_json_dict(), "goal": goal_dict(query)}))
    else:
        print(f"{scenario.name}: {describe(result)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
