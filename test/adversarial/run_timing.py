"""Adversarial sweep (run_timing): usage .venv/bin/python test/adversarial/run_timing.py ARGS (see sys.argv below); prints counts and every violation."""
import sys,time; sys.path.insert(0, __import__('os').path.dirname(__file__))
import harness
t=time.time(); bad=0
for s in range(int(sys.argv[1])):
    try: w=harness.timing_violation(s)
    except Exception as e: w=f"raised {type(e).__name__}: {e}"
    if w: bad+=1; print("seed",s,w)
print("cases",sys.argv[1],"bad",bad,time.time()-t)
