"""The occupancy-grid sweep: generated cases of every family (adversarial/occupancy_cases.py)
planned two-sided and, where asked, under the one-sided models and as dense twins; every answer
judged by the exact referee there (and the torus oracle for 2R and 3R). Prints, per family and
model, how many cases gave each answer and how many were wrong, and each wrong answer's case.

    .venv/bin/python test/adversarial/attack_occupancy.py [--count 40] [--families speckle,slot]
        [--models two_sided,obstacle,free] [--twins 2,5] [--oracle] [--budget 1.0] [--seed 0]
"""
from __future__ import annotations

import argparse
import collections
import json
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from adversarial import occupancy_cases as cases  # noqa: E402


def _run(case, model, budget, labels, tally, wrong_cases, twin_of=None):
    began = time.perf_counter()
    try:
        result = cases.plan(case, model, budget)
    except Exception as error:   # nothing may raise out of plan()
        tally[(case.family, model, "raised")] += 1
        wrong_cases.append((case, model, [f"plan() raised {type(error).__name__}: {error}"]))
        return None
    seconds = time.perf_counter() - began
    answer = cases.answer_of(result)
    tally[(case.family, model, answer)] += 1
    wrong = cases.judge(case, result, model, labels)
    if seconds > budget + 1.0:
        wrong.append(f"answered in {seconds:.2f} s, over the budget {budget} s + 1 s")
    if twin_of is not None and answer != twin_of:
        wrong.append(f"the dense twin answers {answer}, its coarse map {twin_of}")
    if wrong:
        tally[(case.family, model, "WRONG")] += 1
        wrong_cases.append((case, model, wrong))
    return answer


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--count", type=int, default=20, help="cases per family")
    parser.add_argument("--families", default=",".join(cases.FAMILIES))
    parser.add_argument("--models", default="two_sided")
    parser.add_argument("--twins", default="", help="dense-twin factors, e.g. 2,5")
    parser.add_argument("--oracle", action="store_true", help="the torus oracle on 3R cases too (2R always)")
    parser.add_argument("--budget", type=float, default=1.0)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--save", type=Path, help="write each wrong case's scenario here")
    args = parser.parse_args(argv)
    tally, wrong_cases = collections.Counter(), []
    twins = [int(f) for f in args.twins.split(",") if f]
    began = time.perf_counter()
    for family in args.families.split(","):
        for case in cases.generated(family, args.count, args.seed):
            labels = cases.torus_labels(case, 128 if case.arm.n == 2 else 64) \
                if case.arm.n == 2 or args.oracle else {}
            for model in args.models.split(","):
                answer = _run(case, model, args.budget, labels, tally, wrong_cases)
                if model == "two_sided" and answer is not None:
                    for factor in twins:
                        _run(cases.dense_twin(case, factor, case.seed), model, args.budget, labels, tally,
                             wrong_cases, twin_of=answer)
    print(f"{sum(v for k, v in tally.items() if k[2] != 'WRONG')} plans in {time.perf_counter() - began:.0f} s")
    families = sorted({(k[0], k[1]) for k in tally})
    for family, model in families:
        answers = {k[2]: v for k, v in tally.items() if k[:2] == (family, model)}
        print(f"{family:28s} {model:10s} " + ", ".join(f"{a} {n}" for a, n in sorted(answers.items())))
    print(f"wrong answers: {len(wrong_cases)}")
    for case, model, wrong in wrong_cases:
        print(f"- {case.family} seed {case.seed} ({model}): {'; '.join(wrong)}")
        if args.save:
            args.save.mkdir(parents=True, exist_ok=True)
            (args.save / f"{case.family}_{case.seed}_{model}.json").write_text(json.dumps(cases.scenario_yaml(case, model)))
    return 1 if wrong_cases else 0


if __name__ == "__main__":
    sys.exit(main())
