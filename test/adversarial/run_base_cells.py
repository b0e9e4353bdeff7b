"""Adversarial sweep (run_base_cells): usage .venv/bin/python test/adversarial/run_base_cells.py ARGS (see sys.argv below); prints counts and every violation."""
import sys
import time
from pathlib import Path
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # test/: the helpers' root, as pytest's pythonpath
from adversarial import harness
t=time.time(); tot=0; bad=0; s=0; cases=0
while cases < int(sys.argv[1]):
    sc = harness.random_scene(s, 2, limits="most", near_base=True, obstacles=(4,12)); s+=1
    if sc is None: continue
    cases+=1
    for grid in (32, 96, 256):
        n,w = harness.base_cell_violations(sc, grid, seed=s); tot+=n
        if len(w): bad+=1; print("VIOLATION", sc.name, grid, w[:2])
print("cases",cases,"free configurations",tot,"bad",bad,time.time()-t)
