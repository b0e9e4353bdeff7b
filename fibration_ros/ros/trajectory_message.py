"""A verified trajectory as the JointTrajectory the node publishes on ~/trajectory."""
from __future__ import annotations

from typing import Sequence

import numpy as np
from builtin_interfaces.msg import Duration
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from fibration_ros.core.result import Trajectory


def _duration(seconds: float) -> Duration:
    nanoseconds = int(round(seconds * 1e9))
    return Duration(sec=nanoseconds // 1_000_000_000, nanosec=nanoseconds % 1_000_000_000)


def trajectory_to_msg(trajectory: Trajectory, frame_id: str,
                      joint_offsets: Sequence[float] | None = None) -> JointTrajectory:
    """A JointTrajectory for a joint_trajectory_controller: stamp zero means 'start now'.
    ``joint_offsets``: planner angle = controller angle + offset (a URDF's zero pose)."""
    msg = JointTrajectory()
    msg.header.frame_id = frame_id
    msg.joint_names = list(trajectory.joint_names)
    positions = trajectory.positions
    if joint_offsets is not None:
        positions = positions - np.asarray(joint_offsets, dtype=float)
    accelerations = trajectory.accelerations
    if accelerations is None:
        accelerations = [()] * len(positions)
    for q, qd, qdd, t in zip(positions, trajectory.velocities, accelerations,
                             trajectory.time_from_start):
        msg.points.append(JointTrajectoryPoint(positions=[float(v) for v in q],
                                               velocities=[float(v) for v in qd],
                                               accelerations=[float(v) for v in qdd],
                                               time_from_start=_duration(float(t))))
    return msg
