"""Adversarial sweep (run_timing): usage .venv/bin/python test/adversarial/run_timing.py ARGS (see sys.argv below); prints counts and every violation."""
import sys
import time
from pathlib import Path
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # test/: the helpers' root, as pytest's pythonpath
from adversarial import harness
t=time.time(); bad=0
for s in range(int(sys.argv[1])):
    try: w=harness.timing_violation(s)
    except Exception as e: w=f"raised {type(e).__name__}: {e}"
    if w: bad+=1; print("seed",s,w)
print("cases",sys.argv[1],"bad",bad,time.time()-t)
