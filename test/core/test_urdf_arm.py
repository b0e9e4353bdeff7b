"""The planar arm of a URDF: good chains give the arm the URDF describes (checked against an
independent 3-D forward kinematics), every non-planar or ambiguous chain is refused naming the
joint or link."""
import math

import numpy as np
import pytest
import yaml

from fibration_ros.core.kinematics import tip_position
from fibration_ros.planner import FibrationPlanner
from fibration_ros.core.result import Status
from fibration_ros.core.scenario_file import load_scenario
from fibration_ros.core.scene import Query, Scene, SceneError
from fibration_ros.core.urdf_arm import arm_from_urdf
from repo_paths import CONFIG



def joint(name, parent, child, kind="revolute", xyz="0 0 0", rpy="0 0 0", axis="0 0 1",
          limit='<limit lower="-2" upper="2" velocity="1.5" effort="1"/>', extra=""):
    axis_tag = f'<axis xyz="{axis}"/>' if axis is not None else ""
    return (f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
            f'<origin xyz="{xyz}" rpy="{rpy}"/>{axis_tag}{limit if kind == "revolute" else ""}{extra}</joint>')


def robot(*joints, extra_links=()):
    links = set(extra_links)
    for j in joints:
        links |= {j.split('parent link="')[1].split('"')[0], j.split('child link="')[1].split('"')[0]}
    return ('<?xml version="1.0"?><robot name="test">' + "".join(f'<link name="{l}"/>' for l in sorted(links))
            + "".join(joints) + "</robot>")


def three_r(**changes):
    """base -> j1 (at the origin) -> j2 (0.9 along x) -> j3 (0.7) -> tip on a fixed joint (0.5)."""
    spec = {"j1": dict(xyz="0 0 0"), "j2": dict(xyz="0.9 0 0"), "j3": dict(xyz="0.7 0 0"),
            "tip": dict(kind="fixed", xyz="0.5 0 0")}
    for name, change in changes.items():
        spec[name] = {**spec[name], **change}
    return robot(joint("j1", "base", "l1", **spec["j1"]), joint("j2", "l1", "l2", **spec["j2"]),
                 joint("j3", "l2", "l3", **spec["j3"]), joint("tip", "l3", "tool", **spec["tip"]))


def rotation(rpy):
    roll, pitch, yaw = rpy
    rx = np.array([[1, 0, 0], [0, math.cos(roll), -math.sin(roll)], [0, math.sin(roll), math.cos(roll)]])
    ry = np.array([[math.cos(pitch), 0, math.sin(pitch)], [0, 1, 0], [-math.sin(pitch), 0, math.cos(pitch)]])
    rz = np.array([[math.cos(yaw), -math.sin(yaw), 0], [math.sin(yaw), math.cos(yaw), 0], [0, 0, 1]])
    return rz @ ry @ rx


def urdf_tip(chain, q):
    """3-D forward kinematics of a chain [(xyz, rpy, moving)], the URDF way (origin, then joint)."""
    pose, angles = np.eye(4), iter(q)
    for xyz, rpy, moving in chain:
        step = np.eye(4)
        step[:3, :3], step[:3, 3] = rotation(rpy), xyz
        pose = pose @ step
        if moving:
            turn = np.eye(4)
            turn[:3, :3] = rotation((0, 0, next(angles)))
            pose = pose @ turn
    return pose[:2, 3]


def test_the_packaged_5r_urdf_and_its_parameter_file():
    parsed = arm_from_urdf((CONFIG / "planar_5r.urdf").read_text(), "base_link")
    assert parsed.tip_frame == "tool0"          # the only leaf, attached by a fixed joint
    assert parsed.arm.link_lengths == (1.0, 1.0, 0.8, 0.6, 0.4)
    assert parsed.arm.joint_names == tuple(f"joint{i}" for i in range(1, 6))
    assert parsed.arm.joint_limits == ((-2.9, 2.9),) + ((-2.6, 2.6),) * 4
    assert parsed.velocity_limits.tolist() == [1.0, 1.2, 1.5, 2.0, 2.5]
    assert np.all(parsed.joint_offsets == 0)
    params = yaml.safe_load((CONFIG / "planar_5r_urdf.yaml").read_text())["/**"]["ros__parameters"]
    assert params["robot_description"] == (CONFIG / "planar_5r.urdf").read_text()
    same = arm_from_urdf(params["robot_description"], params["base_frame"], params["tip_frame"])
    assert same.arm == parsed.arm
    # the arm plans among the paper's 5R obstacles it names (not proved infeasible)
    scenario = load_scenario(CONFIG / "paper_5r_scenario.yaml")
    assert params["obstacles_file"].endswith("config/paper_5r_scenario.yaml")
    assert not same.arm.outside_limits(scenario.query.start)
    result = FibrationPlanner(Scene(same.arm, scenario.scene.obstacles)).plan(
        Query(scenario.query.start, tuple(params["goal"]), params["goal_tolerance"]), time_budget=30.0)
    assert result.status is Status.FEASIBLE


def test_yawed_origins_offset_links_and_fixed_frames_match_the_urdf_kinematics():
    chain = [((0.0, 0.0, 0.0), (0.0, 0.0, 0.4), False),    # fixed mount, yawed
             ((0.0, 0.0, 0.0), (0.0, 0.0, 0.3), True),     # j1 at the origin, its own yaw
             ((0.6, 0.5, 0.0), (0.0, 0.0, -1.0), True),    # j2 off link 1's x axis
             ((0.2, 0.0, 0.0), (math.pi, math.pi, 0.0), False),  # fixed, a turn of pi about z in rpy form
             ((0.0, -0.8, 0.0), (0.0, 0.0, 0.0), True),    # j3 along -y
             ((0.3, 0.3, 0.0), (0.0, 0.0, 0.0), False)]    # the tip
    names = ["mount", "j1", "j2", "fold", "j3", "tip"]
    links = ["base", "a", "b", "c", "d", "e", "tool"]
    joints = [joint(name, links[i], links[i + 1], "revolute" if moving else "fixed",
                    xyz=" ".join(map(str, xyz)), rpy=" ".join(map(str, rpy)))
              for i, (name, (xyz, rpy, moving)) in enumerate(zip(names, chain))]
    parsed = arm_from_urdf(robot(*joints), "base")
    assert parsed.arm.joint_names == ("j1", "j2", "j3") and parsed.tip_frame == "tool"
    assert parsed.arm.link_lengths == pytest.approx([math.hypot(0.6, 0.5), math.hypot(0.2, 0.8), math.hypot(0.3, 0.3)])
    q = np.random.default_rng(2).uniform(-2, 2, (50, 3))
    expected = np.array([urdf_tip(chain, qi) for qi in q])
    assert tip_position(parsed.arm.link_lengths, parsed.to_planner(q)) == pytest.approx(expected, abs=1e-12)
    assert parsed.to_urdf(parsed.to_planner(q)) == pytest.approx(q)
    # the limits move with the offsets: the URDF's [-2, 2] in planner angles
    lower, upper = parsed.arm.lower, parsed.arm.upper
    assert lower == pytest.approx(-2 + parsed.joint_offsets) and upper == pytest.approx(2 + parsed.joint_offsets)


def test_continuous_joints_no_velocity_and_an_explicit_tip():
    xml = robot(joint("j1", "base", "l1", kind="continuous"),
                joint("j2", "l1", "l2", xyz="1 0 0", limit='<limit lower="-1" upper="1" effort="1" velocity="0"/>'),
                joint("j3", "l2", "l3", xyz="0.5 0 0", kind="continuous"),
                joint("tip", "l3", "tool", kind="fixed", xyz="0.25 0 0"),
                joint("finger", "tool", "finger_link", kind="revolute", xyz="0.1 0 0"))
    parsed = arm_from_urdf(xml, "base", "tool")
    assert parsed.arm.joint_limits == (None, (-1.0, 1.0), None)
    assert parsed.arm.link_lengths == (1.0, 0.5, 0.25)
    assert np.all(np.isinf(parsed.velocity_limits))   # continuous without <limit>, velocity 0: none
    # a branch at the base (a camera beside the arm) is fine once the tip is named
    with_camera = xml.replace("</robot>", '<link name="camera"/>' + joint("cam", "base", "camera", kind="fixed")
                              + "</robot>")
    assert arm_from_urdf(with_camera, "base", "tool").arm == parsed.arm
    with pytest.raises(SceneError, match="leaf links below base_frame 'base'.*set tip_frame"):
        arm_from_urdf(with_camera, "base")


@pytest.mark.parametrize("xml, base, tip, message", [
    (three_r(j2=dict(axis="1 0 0")), "base", None, "joint 'j2': axis \\[1.0, 0.0, 0.0\\] is not along z"),
    (three_r(j2=dict(axis=None)), "base", None, "joint 'j2'.*not along z \\(the URDF default is x\\)"),
    (three_r(j3=dict(axis="0 0 -1")), "base", None, "joint 'j3': axis is -z"),
    (three_r(j2=dict(xyz="0.9 0 0.1")), "base", None, "joint 'j2': origin is off the plane"),
    (three_r(tip=dict(xyz="0.5 0 0.05")), "base", None, "joint 'tip': origin is off the plane"),
    (three_r(j3=dict(rpy="0.3 0 0")), "base", None, "joint 'j3': origin is rotated other than about z"),
    (three_r(j3=dict(rpy="0 3.14159265 0")), "base", None, "joint 'j3': origin is rotated other than about z"),
    (three_r(j2=dict(kind="prismatic")), "base", None, "joint 'j2' is prismatic"),
    (three_r(j3=dict(kind="floating")), "base", None, "joint 'j3' is floating"),
    (three_r(j1=dict(xyz="0.2 0 0")), "base", None, "joint 'j1' is at \\(0.2, 0\\) in 'base'"),
    (three_r(j3=dict(xyz="0 0 0")), "base", None, "joint 'j2' and joint 'j3' are at the same place"),
    (three_r(tip=dict(xyz="0 0 0")), "base", None, "joint 'j3' and tip_frame 'tool' are at the same place"),
    (three_r(j2=dict(limit="")), "base", None, "revolute joint 'j2' has no <limit"),
    (three_r(j2=dict(limit='<limit lower="1" upper="-1" velocity="1" effort="1"/>')), "base", None,
     "'j2' need lower < upper"),
    (three_r(j2=dict(extra='<mimic joint="j1"/>')), "base", None, "joint 'j2' mimics 'j1'"),
    (three_r(), "world", None, "base_frame 'world' is not a link"),
    (three_r(), "base", "flange", "tip_frame 'flange' is not a link"),
    (three_r(), "l2", "l1", "tip_frame 'l1' is not below base_frame 'l2'"),
    (three_r(), "base", "l1", "has 1 revolute joints; the planner needs at least 2"),
    (three_r().replace("</robot>", '<link name="side"/>' + joint("side_joint", "l2", "side", kind="fixed")
                       + "</robot>"), "base", "tool", "link 'l2' branches between base and tip"),
    ("<robot name='x'><link name='a'/>", "a", None, "not valid XML"),
    ("<robot><link name='a'/></robot>", "a", None, "not a valid URDF"),
    ("", "a", None, "robot_description is empty"),
])
def test_non_planar_or_ambiguous_chains_are_refused_by_name(xml, base, tip, message):
    with pytest.raises(SceneError, match=message):
        arm_from_urdf(xml, base, tip)


def test_unknown_tags_do_not_reach_stderr(capfd):
    xml = three_r().replace("</robot>", '<gazebo><plugin name="x"/></gazebo></robot>')
    assert arm_from_urdf(xml, "base").arm.n == 3
    assert capfd.readouterr().err == ""


from hypothesis import given, settings, strategies as st  # noqa: E402


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**31), moving=st.integers(2, 6), fixed=st.integers(0, 3))
def test_random_planar_chains_match_the_urdf_kinematics(seed, moving, fixed):
    rng = np.random.default_rng(seed)
    kinds = ["revolute"] * moving + ["fixed"] * fixed
    rng.shuffle(kinds)
    chain = []
    for i, kind in enumerate(kinds + ["fixed"]):          # the last fixed joint carries the tip
        first_moving = kind == "revolute" and not any(m for _, _, m in chain)
        xyz = (0.0, 0.0, 0.0) if first_moving else (*rng.uniform(-1, 1, 2).tolist(), 0.0)
        chain.append((xyz, (0.0, 0.0, float(rng.uniform(-3, 3))), kind == "revolute"))
    # a fixed joint before the first moving one must not move it off the origin
    first = next(i for i, (_, _, m) in enumerate(chain) if m)
    chain[:first] = [((0.0, 0.0, 0.0), rpy, m) for _, rpy, m in chain[:first]]
    links = [f"link{i}" for i in range(len(chain) + 1)]
    joints = [joint(f"j{i}", links[i], links[i + 1], "revolute" if m else "fixed",
                    xyz=" ".join(map(repr, xyz)), rpy=" ".join(map(repr, rpy)))
              for i, (xyz, rpy, m) in enumerate(chain)]
    try:
        parsed = arm_from_urdf(robot(*joints), "link0")
    except SceneError as error:   # only a link that happens to have (almost) zero length
        assert "same place" in str(error)
        return
    assert parsed.arm.n == sum(m for _, _, m in chain) and parsed.tip_frame == links[-1]
    q = rng.uniform(-2, 2, (20, parsed.arm.n))
    expected = np.array([urdf_tip(chain, qi) for qi in q])
    assert tip_position(parsed.arm.link_lengths, parsed.to_planner(q)) == pytest.approx(expected, abs=1e-9)
