"""Incremental obstacle updates against fresh planners (test/adversarial/run_updates.py at a
modest size): every answer refereed, never feasible against infeasible, stage sets equal.

Full sweep: PYTHONPATH=$PWD /work/main/.venv/bin/python test/adversarial/run_updates.py --count 8 --budget 0.3
"""
import collections

import pytest

from adversarial import run_updates  # noqa: E402
from adversarial import attack  # noqa: E402


@pytest.mark.parametrize("n, seed", [(2, 0), (3, 1), (4, 2)])
def test_update_walks_agree_with_fresh_planners(n, seed):
    made = None
    while made is None:
        made = attack.update_sequence(seed, n, steps=3)
        seed += 1000
    counts = collections.Counter()
    wrongs = run_updates.run_sequence(made, counts, None, budget=0.2, record=False)
    assert counts["updates"] >= 1
    assert not wrongs, [(name, wrong) for name, wrong, _ in wrongs]
