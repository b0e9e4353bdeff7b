"""The last step of an answer: a found path made a verified, controller-ready trajectory."""
from __future__ import annotations

import time

from fibration_ros.core.blending import Polyline
from fibration_ros.core.certified_blends import certified_motion
from fibration_ros.core.densify import densify
from fibration_ros.core.result import PlanResult, Status, Trajectory
from fibration_ros.core.scene import Query, Scene
from fibration_ros.core.termination import TerminationCondition, never
from fibration_ros.core.time_parameterization import JointLimits
from fibration_ros.core.verify import ArmChecker, verify_trajectory


def verified_answer(scene: Scene, validity: ArmChecker, path, query: Query, limits: JointLimits,
                    max_joint_step: float, timings: dict, stop: TerminationCondition = never, *,
                    margin: float) -> PlanResult | None:
    """The feasible answer through ``path`` (None when it fails): densified, verified as a
    polyline under continuous motion, the goal and the joint limits checked at its points; then
    timed within ``limits``, its corners blended where each blend is certified as the controller
    will execute it and keeps ``margin`` (m) where the path does (``certified_blends``). The
    work's link checks count on ``validity``'s counter, its seconds in ``timings``. ``stop``:
    the termination condition of the verification and of the blends' certification, asked
    between their rounds (Terminated when it cuts either short: no answer)."""
    densify_began = time.perf_counter()
    positions = densify(path, max_joint_step)
    timings["densify"] = time.perf_counter() - densify_began
    verify_began = time.perf_counter()
    try:
        check = verify_trajectory(scene, positions, stop)
    finally:
        timings["verify"] = time.perf_counter() - verify_began
    validity.link_checks += check.link_checks
    if not check.ok or not bool(query.reached(scene.arm, positions[-1])):
        return None   # the goal's own test: the tip (point), tip and angle (pose), every joint
    if scene.arm.outside_limits(positions.min(axis=0)) or scene.arm.outside_limits(positions.max(axis=0)):
        return None   # every point inside the box: so is every straight motion between them
    timing_began = time.perf_counter()
    try:
        points, blends = certified_motion(scene, positions, limits, margin=margin, should_stop=stop)
    finally:
        timings["timing"] = time.perf_counter() - timing_began
    validity.link_checks += blends.link_checks
    if points is None:
        return None
    polyline = Polyline.of(positions)
    trajectory = Trajectory.of_points(scene.arm.joint_names, points, blends.to_dict(),
                                      polyline.points[polyline.corners])
    clearance = min(check.min_clearance, blends.min_clearance)
    return PlanResult(Status.FEASIBLE, scene.arm.joint_names, trajectory=trajectory,
                      message=f"feasible: verified trajectory of {len(trajectory.positions)} points, "
                              f"{trajectory.time_from_start[-1]:.2f} s, min clearance {clearance:.3f} m")
