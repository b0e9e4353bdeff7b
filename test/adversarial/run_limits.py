"""Joint limits at awkward places (hair-wide and tiny ranges, ranges across +-pi or below -pi,
exactly [-pi, pi], a hair under or over a full turn, the start exactly on a limit, asymmetric
ranges) and stage certificates at the reach boundary of a limited joint (sector scenes whose goal
lies a hair inside or outside the exact reachable set). Every "feasible" is checked against the
exact scene and the limit box; every "infeasible" is held against the generator's witness, the
witness planners, the limit-aware grid oracle (n <= 3) and RRT-Connect.

PYTHONPATH=$PWD /work/main/.venv/bin/python test/adversarial/run_limits.py --count 40 --budget 0.5 [--first 0] [--only sector] [--rrt 3]
"""
from __future__ import annotations

import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # test/: the helpers' root, as pytest's pythonpath
from adversarial import attack  # noqa: E402
from adversarial import harness  # noqa: E402
from fibration_ros.planner import FibrationPlanner  # noqa: E402

ORACLE_CELLS = {2: 240, 3: 48}


def classes():
    """name -> generator(seed) returning (scenario, witness or None)."""
    def limits(n):
        return lambda s: (lambda made: None if made is None else (made, None))(attack.limits_scene(s, n))

    def sector(n):
        return lambda s: (lambda made: None if made is None else made[:2])(attack.sector_scene(s, n))
    return {"limits_2r": limits(2), "limits_3r": limits(3), "limits_4r": limits(4), "limits_6r": limits(6),
            "sector_2r": sector(2), "sector_3r": sector(3), "sector_4r": sector(4)}


def main(argv=None):
    import argparse
    extra = argparse.ArgumentParser(add_help=False)
    extra.add_argument("--rrt", type=float, default=2.0)
    known, rest = extra.parse_known_args(argv)
    args = harness.sweep_arguments(rest)

    def case(made, counts, out, seed):
        scenario, witness = made
        result = FibrationPlanner(scenario.scene).plan(scenario.query, time_budget=args.budget)
        wrong = attack.referee(scenario, result, counts, witness=witness, oracle_cells=ORACLE_CELLS,
                               witness_budget=args.budget, rrt_seconds=known.rrt)
        if wrong:
            harness.record_wrong(out, scenario.name, wrong, counts, scenario, witness)

    return harness.sweep(classes(), args, case)


if __name__ == "__main__":
    main()
