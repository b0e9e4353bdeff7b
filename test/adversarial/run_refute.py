"""Adversarial sweep (run_refute): usage .venv/bin/python test/adversarial/run_refute.py ARGS (see sys.argv below); prints counts and every violation."""
import sys
from pathlib import Path
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # test/: the helpers' root, as pytest's pythonpath
from adversarial import harness, run_random
from fibration_ros.planner import FibrationPlanner
seeds=[]; s=0; cases=0
family=sys.argv[1]; N=int(sys.argv[2])
make=run_random.classes()[family]
inf=0; refuted=0; oracle_inf=0
while cases<N:
    sc=make(s); s+=1
    if sc is None: continue
    cases+=1
    pl=FibrationPlanner(sc.scene)
    for case in (sc, run_random.second_query(sc, s)):
        if case is None: continue
        r=pl.plan(case.query,time_budget=1.0)
        if r.status.value!='infeasible' or r.certificate.reason.value=='start_outside_limits': continue
        inf+=1
        v=harness.box_oracle(case, 64 if case.scene.arm.n==3 else 400)
        if v=='infeasible': oracle_inf+=1; continue
        w=harness.rrt_witness(case, seconds=15)
        print(case.name, r.certificate.reason.value, r.certificate.stage, "oracle", v, "rrt", None if w is None else len(w), flush=True)
        if w is not None:
            refuted+=1; print("WRONG", case.name); open(__import__('os').path.dirname(__file__) + f'/found/{case.name}.yaml','w').write(harness.scenario_yaml(case,'rrt witness'))
print(family, "cases",cases,"infeasible answers",inf,"oracle-confirmed",oracle_inf,"refuted",refuted)
