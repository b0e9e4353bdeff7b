"""Near-contact geometry the earlier sweeps do not build: a ring of circles or wedge tiles round
the goal whose neighbours leave channels exactly 2 r + gap wide (gap from -1e-6, closed, through
hairs of 1e-12 .. 1e-7 up to the lattice cell 0.04 and beyond) with the last link sliding in
along a channel's midline (an analytic witness: clearance gap / 2 the whole way), and polygons
whose vertex or edge lies r + gap (0 .. 1e-3) from the base. With gap > 0 a ring scene is
feasible, so "infeasible" is a wrong proof; every "feasible" is checked against the exact
scene; base-vertex proofs go to the witness planners, the grid oracle and RRT-Connect. Caged
last links (torus_oracle's caged_link family with gaps 1e-4 .. 0.1 m round the lattice cell and a
nearly tangent circle pair beside the last link) go to the same referees; their proofs at stage 3
and beyond are the ones only the connected lifts give.

PYTHONPATH=$PWD /work/main/.venv/bin/python test/adversarial/run_contact.py --count 40 --budget 0.5 [--first 0] [--only ring]
"""
from __future__ import annotations

import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # test/: the helpers' root, as pytest's pythonpath
from adversarial import attack  # noqa: E402
from adversarial import harness  # noqa: E402
from fibration_ros.planner import FibrationPlanner  # noqa: E402

ORACLE_CELLS = {2: 160, 3: 64}


def classes():
    def ring(n):
        return lambda s: (lambda made: None if made is None else made[:2])(attack.ring_scene(s, n))

    def base(n):
        return lambda s: (lambda made: None if made is None else (made, None))(attack.base_vertex_scene(s, n))
    return {"ring_3r": ring(3), "ring_4r": ring(4), "ring_5r": ring(5),
            "base_vertex_2r": base(2), "base_vertex_3r": base(3), "base_vertex_5r": base(5),
            "caged_3r": lambda s: (lambda made: None if made is None else (made, None))(attack.caged_scene(s, 3)),
            "caged_4r": lambda s: (lambda made: None if made is None else (made, None))(attack.caged_scene(s, 4))}


def main(argv=None):
    args = harness.sweep_arguments(argv)

    def case(made, counts, out, seed):
        scenario, witness = made
        result = FibrationPlanner(scenario.scene).plan(scenario.query, time_budget=args.budget)
        counts[f"truth_{scenario.expect or 'open'}"] += 1
        wrong = attack.referee(scenario, result, counts, witness=witness, oracle_cells=ORACLE_CELLS,
                               witness_budget=args.budget, rrt_seconds=1.0)
        if wrong:
            harness.record_wrong(out, scenario.name, wrong, counts, scenario, witness)

    return harness.sweep(classes(), args, case)


if __name__ == "__main__":
    main()
