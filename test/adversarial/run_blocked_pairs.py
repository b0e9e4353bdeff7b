"""Adversarial sweep (run_blocked_pairs): usage .venv/bin/python test/adversarial/run_blocked_pairs.py ARGS (see sys.argv below); prints counts and every violation."""
import sys
import time
from pathlib import Path
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # test/: the helpers' root, as pytest's pythonpath
from adversarial import harness
t=time.time(); tot=0; bad=0
for s in range(int(sys.argv[1]), int(sys.argv[2])):
    n,v=harness.blocked_pair_violations(s); tot+=n
    if v:
        bad+=1; print("VIOLATION seed",s,{k:v[0][k] for k in v[0] if k!='obstacles'})
print("pairs",tot,"bad seeds",bad,time.time()-t)
