"""Incremental stages equal a rebuild: after every random obstacle change (add, move, remove) a
planner updated with ``update_obstacles`` holds exactly the sets a new planner builds from scratch
-- base free grids and components, every stage's masks, fiber components and representatives,
and the certificates the stages give -- bit for bit."""
import dataclasses

import numpy as np
import pytest

from fibration_ros.stages import certificates
from fibration_ros.planner import FibrationPlanner, Resolution
from fibration_ros.core.scenario_file import load_scenario
from fibration_ros.core.scene import Query, Scene, circle_obstacle, polygon_obstacle
from fibration_ros.core.verify import ArmChecker

SCENARIOS = "../shared/scenarios"
COARSE = Resolution(base_grid=64, lattice_cell=0.08, fiber_samples=32)


def random_obstacle(rng, reach: float, name: str):
    """Inside the reach, or half the time near its rim (where only the outer links reach it and
    the inner stages are kept)."""
    angle, distance = rng.uniform(0, 2 * np.pi), reach * (rng.uniform(0, 1) if rng.random() < 0.5 else
                                                          rng.uniform(0.9, 1.1))
    centre = distance * np.array([np.cos(angle), np.sin(angle)])
    size = rng.uniform(0.05, 0.35)
    if rng.random() < 0.5:
        return circle_obstacle(centre, size, name)
    angles = np.sort(rng.uniform(0, 2 * np.pi, size=int(rng.integers(3, 7))))
    shell = centre + size * np.stack([np.cos(angles), np.sin(angles)], axis=1)
    try:
        return polygon_obstacle(shell, name=name)
    except Exception:   # noqa: BLE001 - a degenerate draw: use a circle instead
        return circle_obstacle(centre, size, name)


def free_of(scene: Scene, obstacle, configurations) -> bool:
    """The obstacle leaves every given configuration free (keeps the chains non-trivial)."""
    checker = ArmChecker(Scene(scene.arm, (obstacle,)))
    return bool((checker.link_clearances(np.asarray(configurations)) > 0).all())


def snapshot(planner: FibrationPlanner, starts, queries, resolution: Resolution) -> list:
    """Everything the stages hold for these starts, as comparable arrays."""
    out = []
    occupancy = None
    for start in starts:
        stages = planner.stage_workspaces(start, resolution)
        occupancy = planner.stages.occupancy[resolution.base_grid]
        out.append(("stages", len(stages)))
        for stage in stages:
            out += [("up", stage.stage, stage.elbow_up), ("down", stage.stage, stage.elbow_down),
                    ("certifiable", stage.certifiable), ("evidence", sorted(stage.evidence.items()))]
            component = stage.fiber_component
            out.append(("component", None if component is None else component))
            reps = stage.representatives
            if reps is not None:
                out += [("parent", reps.parent), ("orientation", reps.orientation)]
            for query in queries:
                certificate = certificates.check_stage(planner.scene, query, stage, {})
                out.append(("certificate", None if certificate is None else
                            (certificate.stage, certificate.reason, certificate.explanation)))
    out += [("free", occupancy.free), ("components", occupancy.components)]
    return out


def assert_same(incremental: list, scratch: list, step: int) -> None:
    assert len(incremental) == len(scratch), f"step {step}: different stage counts"
    for a, b in zip(incremental, scratch):
        assert a[0] == b[0], f"step {step}: {a[0]} vs {b[0]}"
        if isinstance(a[-1], np.ndarray) or isinstance(b[-1], np.ndarray):
            assert a[:-1] == b[:-1]
            assert a[-1] is not None and b[-1] is not None, f"step {step}: {a[:-1]} missing on one side"
            assert a[-1].shape == b[-1].shape and np.array_equal(a[-1], b[-1], equal_nan=True), \
                f"step {step}: {a[:-1]} differs"
        else:
            assert a == b, f"step {step}: {a} vs {b}"


# limited joints 1-3 (interval axes in the base grid) and thick links on the 5R arm
LIMITED = {"joint_limits": ((-2.0, 2.5), (-2.2, 2.2), (-2.5, 2.5), None, None), "link_radius": 0.03}


@pytest.mark.parametrize("path, seed, steps, arm_changes", [
    (f"{SCENARIOS}/paper_3r.yaml", 6, 14, {}),
    (f"{SCENARIOS}/paper_3r.yaml", 2, 14, {}),
    ("config/paper_5r_scenario.yaml", 3, 10, {}),
    ("config/paper_5r_scenario.yaml", 7, 8, LIMITED),
    (f"{SCENARIOS}/slot_thick_5r.yaml", 4, 8, {}),
])
def test_incremental_updates_equal_a_rebuild(path, seed, steps, arm_changes):
    scenario = load_scenario(path)
    arm = dataclasses.replace(scenario.scene.arm, **arm_changes)
    scene = Scene(arm, scenario.scene.obstacles)
    rng = np.random.default_rng(seed)
    start = np.asarray(scenario.query.start, dtype=float)
    # a second start elsewhere: its chain fills other pivot rows of the caches
    other = start + rng.uniform(-0.6, 0.6, size=arm.n)
    other = other if (ArmChecker(scene).link_clearances(other) > 0).all() else start
    starts = [start, other]
    queries = [scenario.query, Query(tuple(start), (0.3 * arm.total_length, -0.5 * arm.total_length), 0.05)]
    obstacles = list(scene.obstacles)
    planner = FibrationPlanner(scene, COARSE)
    snapshot(planner, starts, queries, COARSE)   # fill the caches before the first change
    kinds, kept = [], 0
    for step in range(steps):
        kind = rng.choice(["add", "move", "remove"]) if obstacles else "add"
        if kind in ("move", "remove"):
            index = int(rng.integers(len(obstacles)))
            removed = obstacles.pop(index)
        if kind in ("add", "move"):
            for _ in range(50):
                candidate = random_obstacle(rng, arm.total_length, f"o{step}")
                if free_of(scene, candidate, starts):
                    break
            else:
                candidate = None
            if candidate is not None:
                obstacles.insert(int(rng.integers(len(obstacles) + 1)), candidate)
            elif kind == "move":
                obstacles.append(removed)
        kinds.append(str(kind))
        # deferred updates (a repair's): applied when the next query needs the stages (step
        # 1 mod 4), or folded into the next eager update's one diff (steps 2 and 3 mod 4)
        deferred = step % 4 in (1, 2)
        touched = planner.update_obstacles(obstacles, defer_stages=deferred)
        assert planner.scene.obstacles == tuple(obstacles)
        if deferred and touched:
            assert touched == {"stages": "deferred"}
            if step % 4 == 2:
                continue
            planner.stage_workspaces(starts[0], COARSE)   # applies it
            touched = planner.stages_touched
        assert touched == {} or touched["added"] + touched["removed"] >= 1
        kept += touched.get("stages_kept", 0) + touched.get("bases_kept", 0)
        scratch = FibrationPlanner(Scene(arm, tuple(obstacles)), COARSE)
        assert_same(snapshot(planner, starts, queries, COARSE), snapshot(scratch, starts, queries, COARSE), step)
    assert {"add", "remove"} <= set(kinds) or steps < 3
    assert kept > 0   # some update kept stages: the reuse was exercised, not only the rebuild


def test_the_same_set_keeps_every_stage_and_a_far_change_keeps_the_unreached_ones():
    scenario = load_scenario("config/paper_5r_scenario.yaml")
    planner = FibrationPlanner(scenario.scene, COARSE)
    before = planner.stage_workspaces(scenario.query.start, COARSE)
    assert planner.update_obstacles(planner.scene.obstacles) == {}
    # another order is the same set: nothing is touched, every stage object stays
    touched = planner.update_obstacles(reversed(planner.scene.obstacles))
    assert touched["added"] == touched["removed"] == touched["rows_touched"] == touched["stages_dropped"] == 0
    assert all(a is b for a, b in zip(before, planner.stage_workspaces(scenario.query.start, COARSE)))
    # beyond links 1-3's reach (2.8 m) but within the arm's (3.8 m): R_1R..R_3R stay, the rest is lifted again
    far = circle_obstacle((0.0, -3.5), 0.1, "far")
    touched = planner.update_obstacles(planner.scene.obstacles + (far,))
    after = planner.stage_workspaces(scenario.query.start, COARSE)
    assert [a is b for a, b in zip(before, after)] == [True, True, True, False, False]
    assert touched["stages_kept"] == 1 and touched["stages_dropped"] == 2
