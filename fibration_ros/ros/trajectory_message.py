"""A verified trajectory as the JointTrajectory the node publishes on ~/trajectory."""
from __future__ import annotations

from typing import Sequence

import numpy as np
from builtin_interfaces.msg import Duration
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from fibration_ros.core.result import Trajectory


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
    count = len(positions)
    # whole arrays to Python lists at once: a point costs its message objects, not a loop of floats
    accelerations = [()] * count if trajectory.accelerations is None else np.asarray(
        trajectory.accelerations, dtype=float).tolist()
    nanoseconds = np.round(np.asarray(trajectory.time_from_start, dtype=float) * 1e9).astype(np.int64)
    msg.points = [JointTrajectoryPoint(positions=q, velocities=qd, accelerations=qdd,
                                       time_from_start=Duration(sec=sec, nanosec=nanosec))
                  for q, qd, qdd, sec, nanosec in zip(
                      np.asarray(positions, dtype=float).tolist(),
                      np.asarray(trajectory.velocities, dtype=float).tolist(), accelerations,
                      (nanoseconds // 1_000_000_000).tolist(), (nanoseconds % 1_000_000_000).tolist())]
    return msg
