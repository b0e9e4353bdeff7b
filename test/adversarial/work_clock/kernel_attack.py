"""The tally argument added to the compiled clearance kernel changes no clearance and no motion
verdict: the kernel of 12816ca (read from git, before the tally) and the current one give
bit-identical clearances and certify_motions results on random scenes (many-edge polygons,
holes, circles, thick links, huge and tiny scales) and configurations near contact; and both
agree with the reference checker core/verify.ArmChecker (float clearances to 1e-9 relative,
and every motion the kernel certifies with positive reference end clearances is certified by
the reference's rule or fails only by the reference's rounding slack).

    python test/adversarial/work_clock/kernel_attack.py [--scenes N]
"""
from __future__ import annotations

import argparse
import importlib.util
import math
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[2]
sys.path.insert(0, str(Path(__file__).resolve().parents[2]))  # test/: the helpers' root, as pytest's pythonpath

from fibration_ros.core.verify import ArmChecker  # noqa: E402
from fibration_ros.search import clearance_kernel as new_kernel  # noqa: E402
from fibration_ros.search.search_checker import MIN_INTERVAL, MIN_SWEEP, NEAR_END_SHARE, SearchChecker  # noqa: E402
from adversarial import harness  # noqa: E402


def old_kernel():
    source = subprocess.run(["git", "-C", str(ROOT), "show", "12816ca:fibration_ros/search/clearance_kernel.py"],
                            capture_output=True, text=True, check=True).stdout
    path = Path(tempfile.mkdtemp(prefix="attack_kernel_")) / "old_clearance_kernel.py"
    path.write_text(source)
    spec = importlib.util.spec_from_file_location("old_clearance_kernel", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--scenes", type=int, default=60)
    parser.add_argument("--configs", type=int, default=400)
    args = parser.parse_args()
    old = old_kernel()
    mismatches = reference_gaps = compared_clear = compared_motions = 0
    worst_rel = 0.0
    for seed in range(args.scenes):
        made = harness.witness_scene(seed, 2 + seed % 6) if seed % 2 else harness.random_scene(seed, 2 + seed % 6)
        if made is None:
            continue
        scenario = made[0] if isinstance(made, tuple) else made
        scene = scenario.scene
        rng = np.random.default_rng(seed)
        checker = SearchChecker(scene)
        reference = ArmChecker(scene)
        n = scene.arm.n
        q = rng.uniform(-math.pi, math.pi, (args.configs, n))
        arrays = checker._obstacle_arrays()
        polygons = arrays[:7]   # the old kernel reads the polygons' arrays alone (no runs of edges)
        tally = np.zeros(1, dtype=np.int64)
        c_new = new_kernel.arm_clearances(np.ascontiguousarray(q), *arrays, tally)
        c_old = old.arm_clearances(np.ascontiguousarray(q), *polygons)
        compared_clear += c_new.size
        if not np.array_equal(c_new, c_old):
            mismatches += 1
            print(scenario.name, "clearances differ", np.abs(c_new - c_old).max())
        c_ref = reference.float_clearances(q)
        scale = 1.0 + np.abs(c_ref)
        both = (c_ref < 1e3) & (c_new < 1e3)
        rel = np.abs(np.maximum(c_new, -scene.arm.link_radius) - np.maximum(c_ref, -scene.arm.link_radius))[both]
        rel = (rel / scale[both]).max(initial=0.0)
        # the reference clamps a meeting polygon's distance to 0, the kernel reports a depth: compare where free
        free = (c_ref > 0) & both
        rel_free = (np.abs(c_new - c_ref)[free] / scale[free]).max(initial=0.0)
        worst_rel = max(worst_rel, rel_free)
        if rel_free > 1e-9 or ((c_new > 0) != (c_ref > 0))[both & (np.abs(c_ref) > 1e-9)].any():
            reference_gaps += 1
            print(scenario.name, "kernel vs reference clearance", rel_free)
        qa = q[: args.configs // 2]
        qb = qa + rng.uniform(-0.6, 0.6, qa.shape)
        ca, cb = c_new[: len(qa)], new_kernel.arm_clearances(np.ascontiguousarray(qb), *arrays, tally)
        tail = (MIN_INTERVAL, NEAR_END_SHARE, MIN_SWEEP)
        ok_new, ev_new = new_kernel.certify_motions(np.ascontiguousarray(qa), np.ascontiguousarray(qb), ca, cb,
                                                    checker._reach, *arrays, *tail, tally)
        ok_old, ev_old = old.certify_motions(np.ascontiguousarray(qa), np.ascontiguousarray(qb), ca, cb,
                                             checker._reach, *polygons, *tail)
        compared_motions += len(qa)
        if not (np.array_equal(ok_new, ok_old) and ev_new == ev_old):
            mismatches += 1
            print(scenario.name, "motions differ", (ok_new != ok_old).sum(), ev_new, ev_old)
        ok_ref = reference.certify_motions(qa, qb)
        # the reference subtracts a rounding slack the kernel does not: it may only certify less
        extra = ok_ref & ~ok_new
        if extra.any():
            reference_gaps += 1
            print(scenario.name, "reference certifies motions the kernel does not", int(extra.sum()))
        # a kernel-certified motion the reference refutes on a dense sample would be a wrong verdict
        for i in np.nonzero(ok_new & ~ok_ref)[0][:20]:
            t = np.linspace(0, 1, 401)[:, None]
            dense = qa[i] + t * (qb[i] - qa[i])
            if (reference.float_clearances(dense) <= 0).any():
                reference_gaps += 1
                print(scenario.name, "kernel certified a colliding motion", i)
        # the tally is deterministic
        t1, t2 = np.zeros(1, dtype=np.int64), np.zeros(1, dtype=np.int64)
        new_kernel.arm_clearances(np.ascontiguousarray(q), *arrays, t1)
        new_kernel.arm_clearances(np.ascontiguousarray(q), *arrays, t2)
        if t1[0] != t2[0]:
            mismatches += 1
            print(scenario.name, "tally differs between identical calls", t1, t2)
    print(f"{compared_clear} link clearances and {compared_motions} motions compared: {mismatches} old/new "
          f"mismatches, {reference_gaps} kernel/reference disagreements, worst free relative gap {worst_rel:.3g}")


if __name__ == "__main__":
    main()
