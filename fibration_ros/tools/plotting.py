"""Pictures of scenes, stage workspaces and answers (matplotlib is an optional extra).

- ``plot_result``: a feasible answer as the arm at several times plus the tip path; an infeasible
  one as the stage where the goal dropped out, with the goal and that stage's reachable set.
- ``plot_detj``: R_2R coloured by the sign of det J, with the obstacles and the arm at the start
  (the paper's Fig. 2).
- ``plot_incremental``: R_2R, R_3R, ... for one scene (the paper's Fig. 4).
- ``main``: the ``fibration-figures OUTDIR [SCENARIOS...]`` command that regenerates docs/figures.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from fibration_ros.core.kinematics import joint_positions
from fibration_ros.core.scenario_file import load_scenario
from fibration_ros.core.scene import Circle

# det J > 0 only, det J < 0 only, both (the stage's two inverse-kinematics branches)
BRANCH_COLOURS = {1: (0.20, 0.45, 0.85), -1: (0.85, 0.35, 0.25), 0: (0.55, 0.35, 0.70)}


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _draw_scene(ax, scenario, goal=None, tolerance=None):
    from matplotlib.patches import Circle as CirclePatch
    from matplotlib.patches import PathPatch
    from matplotlib.path import Path as MplPath

    scene = scenario.scene
    query = scenario.query.tip_relaxation(scene.arm)   # a pose or joint goal: its tip disk
    for obstacle in scene.obstacles:
        if isinstance(obstacle, Circle):
            ax.add_patch(CirclePatch(obstacle.center, obstacle.radius, color="0.35", zorder=2))
            continue
        polygon = obstacle.geometry()
        rings = [np.asarray(polygon.exterior.coords)] + [np.asarray(r.coords) for r in polygon.interiors]
        vertices = np.concatenate(rings)
        codes = np.concatenate([[MplPath.MOVETO] + [MplPath.LINETO] * (len(r) - 2) + [MplPath.CLOSEPOLY]
                                for r in rings])
        ax.add_patch(PathPatch(MplPath(vertices, codes), color="0.35", zorder=2))
    goal = query.goal if goal is None else goal
    tolerance = query.goal_tolerance if tolerance is None else tolerance
    ax.add_patch(CirclePatch(goal, max(tolerance, 0.02), color="gold", ec="k", zorder=6))
    ax.plot(*goal, "k*", ms=9, zorder=7, label="goal")
    reach = scene.arm.total_length
    ax.add_patch(CirclePatch((0, 0), reach, fill=False, ls=":", ec="0.6", zorder=1))
    ax.plot(0, 0, "ks", ms=5, zorder=7)
    ax.set_aspect("equal")
    ax.set_xlim(-reach * 1.08, reach * 1.08)
    ax.set_ylim(-reach * 1.08, reach * 1.08)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")


def _draw_arm(ax, scene, q, colour="k", alpha=1.0, width=2.0, label=None):
    points = joint_positions(scene.arm.link_lengths, np.asarray(q, dtype=float))
    linewidth = width + 200 * scene.arm.link_radius  # thick links drawn visibly thicker
    ax.plot(points[:, 0], points[:, 1], "-o", color=colour, alpha=alpha, lw=linewidth, ms=3,
            zorder=5, label=label, solid_capstyle="round")


def _draw_stage(ax, stage, alpha=0.85):
    """The stage's lattice cells, coloured by det J branch, drawn as an image."""
    centers, branch = stage.centers, stage.branch
    if not len(centers):
        return
    cell = stage.cell_size
    low = centers.min(axis=0)
    index = np.rint((centers - low) / cell).astype(int)
    image = np.zeros((index[:, 1].max() + 1, index[:, 0].max() + 1, 4))
    for value, colour in BRANCH_COLOURS.items():
        chosen = branch == value
        image[index[chosen, 1], index[chosen, 0]] = (*colour, alpha)
    extent = (low[0] - cell / 2, low[0] + cell * (image.shape[1] - 0.5),
              low[1] - cell / 2, low[1] + cell * (image.shape[0] - 0.5))
    ax.imshow(image, origin="lower", extent=extent, interpolation="nearest", zorder=1)


def _stage_name(m: int) -> str:
    return f"$R_{{{m}R}}$"


def _branch_handles() -> list:
    from matplotlib.patches import Patch

    labels = {1: "det J > 0 only", -1: "det J < 0 only", 0: "both signs"}
    return [Patch(color=BRANCH_COLOURS[v], label=labels[v]) for v in (1, -1, 0)]


def _legend_below(ax, handles=None) -> None:
    """A legend under the axes, so it never covers the data."""
    handles = (handles or []) + [h for h in ax.get_legend_handles_labels()[0]]
    ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=3,
              fontsize=8, frameon=False)


def _save(fig, path):
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110, bbox_inches="tight")


def plot_result(scenario, result, stages, path, snapshots: int = 7) -> None:
    """One picture of ``result`` for ``scenario``; ``stages`` as from ``stage_workspaces``."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 6.4))
    scene = scenario.scene
    status = result.status.value
    if result.trajectory is not None:
        positions = result.trajectory.positions
        dense = np.linspace(0, len(positions) - 1, 20 * len(positions))
        tips = joint_positions(scene.arm.link_lengths, np.array(
            [np.interp(dense, np.arange(len(positions)), positions[:, j])
             for j in range(positions.shape[1])]).T)[:, -1]
        ax.plot(tips[:, 0], tips[:, 1], "-", color="tab:green", lw=1.5, zorder=4, label="tip path")
        for i, index in enumerate(np.linspace(0, len(positions) - 1, snapshots).round().astype(int)):
            fraction = i / max(snapshots - 1, 1)
            _draw_arm(ax, scene, positions[index], colour=plt.cm.viridis(fraction), alpha=0.9,
                      label="start" if i == 0 else ("end" if i == snapshots - 1 else None))
        times = result.trajectory.time_from_start
        title = (f"{scenario.name}: feasible\n{len(positions)} points, {times[-1]:.1f} s at "
                 "1 rad/s")
    else:
        _draw_arm(ax, scene, scenario.query.start, label="start")
        certificate = result.certificate
        branches = None
        if certificate is not None and 1 <= certificate.stage <= len(stages):
            m = certificate.stage
            _draw_stage(ax, stages[m - 1])
            branches = _branch_handles()
            remaining = sum(scene.arm.link_lengths[m:])
            from matplotlib.patches import Circle as CirclePatch

            # The goal is out of stage reach: this disk, the positions of joint m+1 from which the
            # remaining links could reach the goal, misses the stage's reachable set.
            relaxed = scenario.query.tip_relaxation(scene.arm)
            ax.add_patch(CirclePatch(relaxed.goal, remaining + relaxed.goal_tolerance,
                                     fill=False, ec="darkorange", ls="--", lw=1.5, zorder=6,
                                     label=f"where joint {m + 1} would have to be"))
            title = (f"{scenario.name}: infeasible at stage {m}\n({certificate.reason.value}): "
                     f"{_stage_name(m)} misses the dashed disk")
        elif certificate is not None:
            title = f"{scenario.name}: infeasible before any stage ({certificate.reason.value})"
        else:
            title = f"{scenario.name}: {status} ({result.reason.value if result.reason else ''})"
    if result.trajectory is not None:
        branches = None
    _draw_scene(ax, scenario)
    ax.set_title(title, fontsize=10)
    _legend_below(ax, branches)
    _save(fig, path)
    plt.close(fig)


def plot_detj(scenario, stages, path) -> None:
    """R_2R coloured by det J sign, the obstacles and the arm at the start (paper Fig. 2)."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 6.4))
    _draw_stage(ax, stages[1])
    _draw_scene(ax, scenario)
    _draw_arm(ax, scenario.scene, scenario.query.start, label="arm at start")
    ax.set_title(f"{scenario.name}: {_stage_name(2)} of the start's base component,\n"
                 "coloured by the sign of det J", fontsize=10)
    _legend_below(ax, _branch_handles())
    _save(fig, path)
    plt.close(fig)


def plot_incremental(scenario, stages, path) -> None:
    """R_2R, R_3R, ..., R_nR side by side (paper Fig. 4)."""
    plt = _pyplot()
    shown = stages[1:]
    fig, axes = plt.subplots(1, len(shown), figsize=(3.6 * len(shown), 4.4),
                             layout="constrained")
    for i, (ax, stage) in enumerate(zip(np.atleast_1d(axes), shown)):
        _draw_stage(ax, stage)
        _draw_scene(ax, scenario)
        _draw_arm(ax, scenario.scene, scenario.query.start, width=1.2, label="arm at start")
        ax.set_title(f"{_stage_name(stage.stage)}: {stage.cell_count} cells", fontsize=10)
        ax.tick_params(labelsize=8)
        if i:
            ax.set_ylabel("")
    first = np.atleast_1d(axes)[0]
    # one legend for all panels, under them
    fig.legend(handles=_branch_handles() + first.get_legend_handles_labels()[0],
               loc="outside lower center", ncol=5, fontsize=8, frameon=False)
    fig.suptitle(f"{scenario.name}: the stage workspaces, coloured by the sign of det J",
                 fontsize=11)
    _save(fig, path)
    plt.close(fig)


def figures_for(scenario, outdir: Path, time_budget: float = 10.0) -> list[Path]:
    """Every figure one scenario gives: its answer, and for 3R/5R the det J and stage pictures
    (a figure is drawn once, so its plan gets more time than the CLI's default)."""
    from fibration_ros.planner import FibrationPlanner

    planner = FibrationPlanner(scenario.scene)
    result = planner.plan(scenario.query, time_budget=time_budget)
    stages = planner.stage_workspaces(scenario.query.start)
    written = [outdir / f"{scenario.name}.png"]
    plot_result(scenario, result, stages, written[-1])
    if stages and scenario.scene.arm.n == 3:
        written.append(outdir / f"{scenario.name}_r2r_detj.png")
        plot_detj(scenario, stages, written[-1])
    if stages and scenario.scene.arm.n == 5 and result.trajectory is not None:
        written.append(outdir / f"{scenario.name}_incremental.png")
        plot_incremental(scenario, stages, written[-1])
    return written


def _bundled_scenarios() -> list[Path]:
    """The scenario files the package ships (config/, in its share folder or the checkout)."""
    from fibration_ros.ros.package_paths import resolve_path
    try:
        return sorted(resolve_path("package://fibration_ros/config").glob("*_scenario.yaml"))
    except Exception:   # noqa: BLE001 - not installed anywhere: no defaults, the caller says so
        return []


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        prog="fibration-figures",
        description="Regenerate figures (answer, R_2R by det J, incremental stages) for scenarios.")
    parser.add_argument("outdir", type=Path, help="directory for the PNG files, e.g. docs/figures")
    parser.add_argument("scenarios", nargs="*", type=Path,
                        help="scenario YAML files (default: the package's config/*_scenario.yaml)")
    args = parser.parse_args(argv)
    files = args.scenarios or _bundled_scenarios()
    if not files:
        print("fibration-figures: error: no scenario files given or found", file=sys.stderr)
        return 2
    for file in files:
        for written in figures_for(load_scenario(file), args.outdir):
            print(written)
    return 0


if __name__ == "__main__":
    sys.exit(main())
