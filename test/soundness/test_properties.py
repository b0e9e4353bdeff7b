"""Property tests on random small scenes: trajectories never collide, proofs are never wrong."""
import math
from collections import deque

import numpy as np
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from fibration_ros.core.kinematics import tip_position
from fibration_ros.planner import FibrationPlanner, Resolution
from fibration_ros.core.result import Status
from fibration_ros.core.scene import Arm, Query, Scene, circle_obstacle, polygon_obstacle
from fibration_ros.core.verify import ArmChecker
from oracles.independent_checker import check_trajectory

COARSE = Resolution(base_grid=128, lattice_cell=0.06, fiber_samples=48, search_step=0.08, orientation_bins=48)


@st.composite
def scenes(draw, links=st.integers(3, 5)):
    n = draw(links)
    lengths = tuple(draw(st.floats(0.3, 1.0)) for _ in range(n))
    reach = sum(lengths)
    obstacles = []
    for index in range(draw(st.integers(1, 5))):
        radius = draw(st.floats(0.15, 1.3)) * reach
        angle = draw(st.floats(-math.pi, math.pi))
        center = [radius * math.cos(angle), radius * math.sin(angle)]
        size = draw(st.floats(0.05, 0.4))
        if draw(st.booleans()):
            obstacles.append(circle_obstacle(center, size, f"c{index}"))
        else:
            turn = draw(st.floats(0, math.pi))
            corners = [[center[0] + size * math.cos(turn + k * 2 * math.pi / 3),
                        center[1] + size * math.sin(turn + k * 2 * math.pi / 3)] for k in range(3)]
            obstacles.append(polygon_obstacle(corners, name=f"p{index}"))
    scene = Scene(Arm(lengths), tuple(obstacles))
    start = tuple(draw(st.floats(-math.pi, math.pi)) for _ in range(n))
    assume((ArmChecker(scene).link_clearances(np.array(start)) > 0).all())
    goal_radius = draw(st.floats(0.0, 1.1)) * reach
    goal_angle = draw(st.floats(-math.pi, math.pi))
    goal = (goal_radius * math.cos(goal_angle), goal_radius * math.sin(goal_angle))
    return scene, Query(start, goal, 0.1)


@st.composite
def caged_scenes(draw):
    """Two posts near the base pin link 1 to a sector; the goal lies somewhere around the arm."""
    lengths = tuple(draw(st.floats(0.4, 1.0)) for _ in range(3))
    middle = draw(st.floats(-math.pi, math.pi))
    half_sector = draw(st.floats(0.2, 1.2))
    post_radius = draw(st.floats(0.25, 0.8)) * lengths[0]
    size = draw(st.floats(0.03, 0.08))
    posts = tuple(circle_obstacle([post_radius * math.cos(middle + side * half_sector),
                                   post_radius * math.sin(middle + side * half_sector)], size, f"post{side}")
                  for side in (-1, 1))
    scene = Scene(Arm(lengths), posts)
    start = (middle, draw(st.floats(-math.pi, math.pi)), draw(st.floats(-math.pi, math.pi)))
    assume((ArmChecker(scene).link_clearances(np.array(start)) > 0).all())
    goal_angle = middle + math.pi + draw(st.floats(-1.5, 1.5))
    goal_radius = draw(st.floats(0.3, 1.0)) * sum(lengths)
    return scene, Query(start, (goal_radius * math.cos(goal_angle), goal_radius * math.sin(goal_angle)), 0.1)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(scenes())
def test_no_returned_trajectory_collides(problem):
    scene, query = problem
    result = FibrationPlanner(scene, COARSE, max_refinements=0).plan(query, time_budget=1.0)
    if result.status is Status.FEASIBLE:
        report = check_trajectory(scene, query, result.trajectory.positions)
        assert report.ok, report.detail
    else:
        assert result.trajectory is None


def brute_force_path(scene: Scene, query: Query, cells: int = 56):
    """BFS over the full T^3 grid of cell centres; the path runs from the start to a goal cell."""
    checker = ArmChecker(scene)
    axis = -math.pi + (np.arange(cells) + 0.5) * 2 * math.pi / cells
    grid = np.stack(np.meshgrid(axis, axis, axis, indexing="ij"), axis=-1).reshape(-1, 3)
    free = np.concatenate([checker.link_clearances(chunk).min(axis=1) > 0
                           for chunk in np.array_split(grid, 16)]).reshape(cells, cells, cells)
    tips = tip_position(scene.arm.link_lengths, grid).reshape(cells, cells, cells, 2)
    goal = np.linalg.norm(tips - np.asarray(query.goal), axis=-1) <= query.goal_tolerance
    start_cell = tuple(int(((q + math.pi) % (2 * math.pi)) // (2 * math.pi / cells)) for q in query.start)
    if not free[start_cell]:
        return None
    parent = {start_cell: None}
    queue = deque([start_cell])
    while queue:
        cell = queue.popleft()
        if goal[cell]:
            path = []
            while cell is not None:
                path.append(cell)
                cell = parent[cell]
            # unwrapped joint values along the path, starting from the true start
            steps = np.diff(np.array(path[::-1]), axis=0)
            steps = (steps + cells // 2) % cells - cells // 2
            first = np.array([axis[i] for i in start_cell])
            first += np.round((np.array(query.start) - first) / (2 * math.pi)) * 2 * math.pi
            centres = first + np.vstack([np.zeros(3), np.cumsum(steps, axis=0)]) * 2 * math.pi / cells
            return np.vstack([np.array(query.start), centres])
        for axis_index in range(3):
            for delta in (-1, 1):
                neighbour = list(cell)
                neighbour[axis_index] = (neighbour[axis_index] + delta) % cells
                neighbour = tuple(neighbour)
                if free[neighbour] and neighbour not in parent:
                    parent[neighbour] = cell
                    queue.append(neighbour)
    return None


@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(st.one_of(scenes(links=st.just(3)), caged_scenes()))
def test_brute_force_never_finds_a_path_where_the_planner_proves_none(problem):
    scene, query = problem
    result = FibrationPlanner(scene, COARSE, max_refinements=0).plan(query, time_budget=1.0)
    if result.status is not Status.INFEASIBLE:
        return
    path = brute_force_path(scene, query)
    if path is not None:
        # a grid path is only evidence once it is a real continuous motion
        report = check_trajectory(scene, query, path)
        assert not report.ok, f"planner proved {result.certificate.reason.value} but a path exists"
