"""The node's parameters: what it declares (with descriptors and ranges), and reading them
back as one dict for ``settings.settings_from_parameters``."""
from __future__ import annotations

from dataclasses import dataclass

import difflib
from typing import Iterable

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.parameter import Parameter

from fibration_ros.ros.obstacle_messages import MAX_POLYGON_POINTS
from fibration_ros.ros.obstacles_file import MAX_OBSTACLES_FILE_BYTES


@dataclass(frozen=True)
class Spec:
    """One parameter of the node: its default, description and the range ROS enforces."""

    name: str
    default: object  # a value, or a Parameter.Type for parameters without a default
    description: str
    constraints: str = ""
    floating_range: tuple[float, float] | None = None
    integer_range: tuple[int, int] | None = None
    read_only: bool = False
    dynamic_typing: bool = False   # a number or a list of numbers (default None: not set)

    def descriptor(self) -> ParameterDescriptor:
        descriptor = ParameterDescriptor(description=self.description,
                                         additional_constraints=self.constraints,
                                         read_only=self.read_only, dynamic_typing=self.dynamic_typing)
        if self.floating_range:
            descriptor.floating_point_range = [FloatingPointRange(
                from_value=self.floating_range[0], to_value=self.floating_range[1], step=0.0)]
        if self.integer_range:
            descriptor.integer_range = [IntegerRange(
                from_value=self.integer_range[0], to_value=self.integer_range[1], step=1)]
        return descriptor


PARAMETERS = (
    Spec("link_lengths", [1.0, 1.0, 0.8, 0.6, 0.4], "link lengths (m), base link first",
         "at least 2 entries, all > 0"),
    Spec("joint_names", Parameter.Type.STRING_ARRAY,
         "joint names as in joint_states and the trajectory (default joint1..jointN)",
         "same length as link_lengths, distinct"),
    Spec("joint_limits_lower", Parameter.Type.DOUBLE_ARRAY, "lower joint limits (rad), -.inf "
         "for a continuous joint (unset or empty: all continuous)",
         "one per joint, below joint_limits_upper"),
    Spec("joint_limits_upper", Parameter.Type.DOUBLE_ARRAY, "upper joint limits (rad), .inf "
         "for a continuous joint", "one per joint"),
    Spec("robot_description", "", "the robot's URDF (XML); when set, the chain from base_frame "
         "to tip_frame defines the arm instead of link_lengths, joint_names and joint_limits_*; "
         "the robot_description topic sets it too", "a planar chain of revolute/continuous joints"),
    Spec("tip_frame", "", "the URDF link at the arm's tip (empty: the chain's only leaf)"),
    Spec("link_radius", 0.0, "links are segments thickened by this radius (m)",
         floating_range=(0.0, 1.0)),
    Spec("base_frame", "base_link", "frame of the obstacles, the goal and the markers",
         "non-empty"),
    Spec("obstacles_file", "", "scenario-format YAML whose obstacles are static "
         "(a path or package://fibration_ros/...); empty for none"),
    Spec("goal", Parameter.Type.DOUBLE_ARRAY, "end-effector goal [x, y] (m) until ~/goal "
         "sets another", "2 entries, or empty for none"),
    Spec("goal_tolerance", 0.02, "the final tip must be within this of the goal (m)",
         floating_range=(0.001, 1.0)),
    Spec("goal_orientation_tolerance", 0.02, "a pose goal's last link must end within this of its "
         "angle (rad)", floating_range=(0.001, 3.14)),
    Spec("goal_joint_tolerance", 0.01, "a joint goal's joints must each end within this of "
         "their targets (rad)", floating_range=(0.0001, 1.0)),
    Spec("base_grid", 256, "cells per side of the base stage's grid",
         integer_range=(32, 2048)),
    Spec("lattice_cell", 0.04, "workspace lattice cell size (m)",
         floating_range=(0.005, 0.5)),
    Spec("fiber_samples", 64, "samples per fiber", integer_range=(16, 1024)),
    Spec("search_step", 0.05, "search step (m)", floating_range=(0.005, 0.5)),
    Spec("auto_replan", False, "replan when the goal or obstacles change, or when the arm "
         "leaves the last plan"),
    Spec("max_joint_velocity", 1.0, "joint speed limit for timing the trajectory (rad/s; with "
         "robot_description, the smaller of this and the URDF's, per joint)",
         floating_range=(0.01, 100.0)),
    Spec("max_joint_acceleration", 2.0, "joint acceleration limit for timing the trajectory "
         "(rad/s^2)", floating_range=(0.01, 1000.0)),
    Spec("max_joint_jerk", None, "joint jerk limit for timing the trajectory (rad/s^3): one "
         "number for every joint or one per joint; unset or empty: no jerk limit "
         "(acceleration-limited)", "positive and finite", dynamic_typing=True),
    Spec("obstacles_durability", "volatile", "durability of the ~/obstacles subscription",
         "volatile or transient_local", read_only=True),
    Spec("planning_timeout", 5.0, "time budget of one plan, stage workspaces included (s)",
         floating_range=(0.05, 600.0)),
    Spec("seed", 0, "seed of the search's random draws: the same inputs, planning_timeout and "
         "seed give the same trajectory in any process (the plan's steps are scheduled by the "
         "work they do), unless the wall clock cuts the plan short at planning_timeout (under "
         "load, for one): such a plan can end otherwise",
         integer_range=(0, 2**31 - 1)),
    Spec("occupied_threshold", 65, "~/occupancy_grid cells at or above this are occupied",
         "above free_threshold", integer_range=(0, 100)),
    Spec("free_threshold", 25, "~/occupancy_grid cells at or below this (and not -1) are free; -1 and the "
         "values between the thresholds are unknown", "below occupied_threshold", integer_range=(0, 100)),
    Spec("unknown_space", "two_sided", "what the grid's unknown cells count as: two_sided (a trajectory avoids "
         "them, a proof lets them be free), obstacle or free", "two_sided, obstacle or free"),
    Spec("max_obstacles", 256, "dynamic obstacles kept at most; further new ids are refused",
         integer_range=(1, 100000)),
    Spec("max_polygon_points", MAX_POLYGON_POINTS, "points per ~/obstacles polygon and per "
         "obstacles_file ring at most; larger ones are refused", integer_range=(3, 100000)),
    Spec("max_obstacles_file_bytes", MAX_OBSTACLES_FILE_BYTES, "obstacles_file is read only "
         "if it is a regular file of at most this size (bytes)",
         integer_range=(1024, 64 << 20)),
)
# declared by rclpy itself for every node
BUILTIN = ("use_sim_time", "start_type_description_service")


class StartupError(Exception):
    """Start-up parameters that cannot work; main() prints it as one line, with the name the
    node was given."""

    def __init__(self, message: str, node_name: str):
        super().__init__(message)
        self.node_name = node_name


def unmatched(names: Iterable[str]) -> list[str]:
    """One sentence per override that matches no declared parameter (rclpy would ignore it in
    silence), with the closest declared name when one is close."""
    declared = [spec.name for spec in PARAMETERS] + list(BUILTIN)
    sentences = []
    for name in sorted(set(names) - set(declared)):
        close = difflib.get_close_matches(name, declared, n=1, cutoff=0.6)
        hint = f" (did you mean '{close[0]}'?)" if close else ""
        sentences.append(f"parameter '{name}' is not a parameter of this node{hint}; "
                         "it is ignored")
    return sentences


def declare(node) -> None:
    for spec in PARAMETERS:
        node.declare_parameter(spec.name, spec.default, spec.descriptor())


def current_values(node, overrides=()) -> dict:
    """Every declared parameter's value (None = not set), with ``overrides`` applied."""
    values = {spec.name: node.get_parameter_or(spec.name, None) for spec in PARAMETERS}
    values = {name: (p.value if p is not None else None) for name, p in values.items()}
    values.update({p.name: p.value for p in overrides})
    return values
