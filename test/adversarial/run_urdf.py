"""URDF-loaded arms: random planar chains with yawed joint origins, origins off the link's x
axis (offsets in the zero pose), fixed frames between moving joints, revolute limits written in
URDF angles (some across +-pi after the offset), continuous joints; and the packaged
config/planar_5r.urdf. The planner plans in its own angles; the answer is converted back with
``to_urdf`` and refereed in URDF terms only, by a 3-D forward kinematics of the URDF's origins
written here: every published point inside the URDF's <limit> box, the first point the URDF
start, the straight segments between consecutive moving joints' origins (and the tip frame)
collision-free at every published point and at dense samples between them (joint steps of at
most 2e-3 rad, exact shapely distances), the tip frame within the tolerance. An "infeasible" is
held against the witness planners and RRT-Connect on the planner-angle scene (whose geometry the
3-D kinematics confirms for its first point).

PYTHONPATH=$PWD /work/main/.venv/bin/python test/adversarial/run_urdf.py --count 30 --budget 0.5 [--first 0]
"""
from __future__ import annotations

import dataclasses
import math
import sys
from pathlib import Path

import numpy as np
import shapely

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # test/: the helpers' root, as pytest's pythonpath
from adversarial import attack  # noqa: E402
from adversarial import harness  # noqa: E402
from fibration_ros.planner import FibrationPlanner  # noqa: E402
from fibration_ros.core.scenario_file import Scenario  # noqa: E402
from fibration_ros.core.scene import Query, Scene  # noqa: E402
from fibration_ros.core.urdf_arm import arm_from_urdf  # noqa: E402

CONFIG = HERE.parents[1] / "config"
DENSE_STEP = 2e-3


def urdf_points(chain, q):
    """(len(q), moving + 1, 2): the origins of the moving joints and the tip frame, by the URDF's
    rule (origin transform, then the joint's rotation about its +z axis), composed in the plane
    (every origin is an xy shift and a yaw)."""
    q = np.atleast_2d(np.asarray(q, dtype=float))
    position = np.zeros((len(q), 2))
    heading = np.zeros(len(q))
    out, k = [], 0
    for (x, y, yaw), moving in chain:
        c, s = np.cos(heading), np.sin(heading)
        position = position + np.stack([c * x - s * y, s * x + c * y], axis=1)
        heading = heading + yaw
        if moving:
            out.append(position)
            heading = heading + q[:, k]
            k += 1
    out.append(position)
    return np.stack(out, axis=1)


def random_urdf(rng, moving: int):
    """(xml, chain, urdf limits) of a random planar chain from 'base' to 'tool'."""
    kinds = ["revolute" if rng.random() < 0.7 else "continuous" for _ in range(moving)]
    sequence = []
    for i, kind in enumerate(kinds):
        if i > 0 and rng.random() < 0.3:
            sequence.append(("fixed", None))   # a mounting frame between moving joints
        sequence.append((kind, i))
    sequence.append(("fixed", None))          # the tip frame
    chain, joints, limits, links = [], [], [], ["base"]
    for index, (kind, which) in enumerate(sequence):
        first = which == 0
        length = rng.uniform(0.3, 0.9)
        side = rng.normal(0, 0.25)             # the origin off the previous link's x axis
        x, y = (0.0, 0.0) if first else (length, side)
        yaw = float(rng.uniform(-math.pi, math.pi)) if rng.random() < 0.6 else 0.0
        child = f"l{index}"
        limit = ""
        if kind == "revolute":
            lo = rng.uniform(-3.0, 1.0)
            hi = lo + rng.uniform(0.3, 5.5)
            limits.append((lo, hi))
            limit = f'<limit lower="{lo!r}" upper="{hi!r}" velocity="1.0" effort="1"/>'
        elif kind == "continuous":
            limits.append(None)
        axis = '<axis xyz="0 0 1"/>' if kind != "fixed" else ""
        joints.append(f'<joint name="j{index}" type="{kind}"><parent link="{links[-1]}"/><child link="{child}"/>'
                      f'<origin xyz="{x!r} {y!r} 0" rpy="0 0 {yaw!r}"/>{axis}{limit}</joint>')
        chain.append(((x, y, yaw), kind != "fixed"))
        links.append(child)
    links[-1] = "tool"
    joints[-1] = joints[-1].replace(f'child link="l{len(sequence) - 1}"', 'child link="tool"')
    xml = ('<?xml version="1.0"?><robot name="r">' + "".join(f'<link name="{l}"/>' for l in links)
           + "".join(joints) + "</robot>")
    return xml, chain, limits


def packaged_5r():
    xml = (CONFIG / "planar_5r.urdf").read_text()
    import xml.etree.ElementTree as ET
    root = ET.fromstring(xml)
    chain, limits = [], []
    for j in root.iter("joint"):
        origin = j.find("origin")
        xyz = [float(v) for v in origin.get("xyz").split()]
        rpy = [float(v) for v in origin.get("rpy").split()]
        moving = j.get("type") != "fixed"
        chain.append(((xyz[0], xyz[1], rpy[2]), moving))
        if moving:
            limit = j.find("limit")
            limits.append(None if j.get("type") == "continuous" else (float(limit.get("lower")), float(limit.get("upper"))))
    return xml, chain, limits


def urdf_case(seed: int):
    rng = np.random.default_rng(seed)
    if seed % 5 == 0:
        xml, chain, limits = packaged_5r()
        base = "base_link"
    else:
        xml, chain, limits = random_urdf(rng, int(rng.integers(2, 6)))
        base = "base"
    try:
        parsed = arm_from_urdf(xml, base)
    except Exception as error:   # a random chain with a zero-length link: refused, fine
        if "same place" in str(error):
            return None
        raise
    radius = float(rng.choice([0.0, 0.02, 0.06]))
    arm = dataclasses.replace(parsed.arm, link_radius=radius)
    total = arm.total_length
    low = np.array([lim[0] if lim else -math.pi for lim in limits])
    high = np.array([lim[1] if lim else math.pi for lim in limits])
    start_urdf = rng.uniform(low, high)
    if rng.random() < 0.3:   # exactly on a URDF limit
        j = int(rng.integers(len(limits)))
        if limits[j]:
            start_urdf[j] = limits[j][int(rng.integers(2))]
    obstacles = attack._obstacles(rng, total, int(rng.integers(1, 7)))
    scene = Scene(arm, tuple(obstacles))
    start = parsed.to_planner(start_urdf)
    # the planner's arm and the URDF agree at the start (or the case is the bug)
    if not np.allclose(urdf_points(chain, start_urdf)[0], harness.joint_positions(arm.link_lengths, start), atol=1e-9):
        raise AssertionError(f"seed {seed}: planner kinematics differ from the URDF at the start")
    if not attack._start_clear(scene, start):
        return None
    goal_q = rng.uniform(low, high)
    goal = urdf_points(chain, goal_q)[0, -1] + rng.normal(0, 0.05, 2)
    tolerance = float(rng.choice([0.01, 0.03]))
    scenario = Scenario(f"urdf_{arm.n}r_{seed}", scene, Query(tuple(map(float, start)), tuple(map(float, goal)), tolerance))
    return scenario, (parsed, chain, limits, start_urdf)


def check_in_urdf_terms(scenario, result, parsed, chain, limits, start_urdf) -> str | None:
    q_urdf = parsed.to_urdf(np.asarray(result.trajectory.positions))
    if not np.allclose(q_urdf[0], start_urdf, atol=1e-9):
        return "first URDF point is not the URDF start"
    for j, limit in enumerate(limits):
        if limit and (q_urdf[:, j].min() < limit[0] - 1e-12 or q_urdf[:, j].max() > limit[1] + 1e-12):
            return f"URDF joint {j} leaves its <limit> [{limit[0]}, {limit[1]}]"
    steps = np.diff(q_urdf, axis=0)
    counts = np.maximum(1, np.ceil(np.abs(steps).max(axis=1) / DENSE_STEP).astype(int))
    dense = np.vstack([q_urdf[:1]] + [q_urdf[i] + (np.arange(1, c + 1)[:, None] / c) * steps[i]
                                      for i, c in enumerate(counts)])
    points = urdf_points(chain, dense)
    tip = points[-1, -1]
    if np.hypot(*(tip - np.asarray(scenario.query.goal))) > scenario.query.goal_tolerance:
        return "URDF tip frame misses the goal"
    lines = shapely.linestrings(np.stack([points[:, :-1], points[:, 1:]], axis=2).reshape(-1, 2, 2))
    radius = scenario.scene.arm.link_radius
    for obstacle in scenario.scene.obstacles:
        shape = (shapely.Point(obstacle.center).buffer(obstacle.radius, 256) if hasattr(obstacle, "radius")
                 else shapely.Polygon(obstacle.shell, obstacle.holes))
        distance = shapely.distance(lines, shape)
        if hasattr(obstacle, "radius"):   # exact for circles: distance to the centre minus radius
            distance = shapely.distance(lines, shapely.Point(obstacle.center)) - obstacle.radius
        if distance.min() <= radius:
            at = int(distance.argmin()) // (points.shape[1] - 1)
            return f"URDF link meets {obstacle.name} at dense sample {at} (distance {distance.min():.3g} <= {radius})"
    return None


def main(argv=None):
    args = harness.sweep_arguments(argv)

    def case(made, counts, out, seed):
        scenario, urdf = made
        result = FibrationPlanner(scenario.scene).plan(scenario.query, time_budget=args.budget)
        wrong = attack.referee(scenario, result, counts, witness_budget=args.budget, rrt_seconds=1.0)
        if not wrong and result.status.value == "feasible":
            counts["urdf_checked"] += 1
            wrong = check_in_urdf_terms(scenario, result, *urdf)
        if wrong:
            harness.record_wrong(out, scenario.name, wrong, counts, scenario)

    return harness.sweep({"urdf": urdf_case}, args, case)


if __name__ == "__main__":
    main()
