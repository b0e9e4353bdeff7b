"""docs/benchmarks.md, its plots and the README headline from one run of run_benchmarks.py."""
from __future__ import annotations

import re
import statistics
from pathlib import Path

from benchmarks import ompl_peer
from benchmarks import scenes

README_BEGIN, README_END = "<!-- benchmark-headline:begin -->", "<!-- benchmark-headline:end -->"


def _median(values):
    values = list(values)
    return statistics.median(values) if values else float("nan")


def _t(values) -> str:
    values = list(values)
    if not values:
        return "-"
    if len(values) == 1:
        return f"{values[0]:.3f}"
    return f"{_median(values):.3f} ({min(values):.3f}-{max(values):.3f})"


def _solved_times(peer, key="times"):
    return [t for t, o in zip(peer[key], peer["outcomes"]) if o == "feasible"]


def _total_times(peer):
    return [t + s for t, s, o in zip(peer["times"], peer["simplify"], peer["outcomes"]) if o == "feasible"]


def _ours_outcome(ours) -> str:
    text = ours["outcome"]
    if "stage" in ours:
        text += f" (stage {ours['stage']}, {ours['reason']})"
    elif ours.get("reason"):
        text += f" ({ours['reason']})"
    return text


def _peer_time(peer, limit) -> str:
    if peer["outcome"] == "not_run":
        return "not run"
    if not peer["solved"]:
        return f">{limit:g} ({peer['outcome']})" if peer["outcome"] == "timeout" else peer["outcome"]
    return _t(_solved_times(peer))


def _both_solved(row, planner) -> bool:
    peer = row[planner]
    return row["ours"]["outcome"] == "feasible" and peer["solved"] == peer["runs"] and peer["runs"] > 0


def _ratio(row, planner, total=False) -> float | None:
    if not _both_solved(row, planner):
        return None
    peer = row[planner]
    theirs = _median(_total_times(peer) if total else _solved_times(peer))
    return _median(row["ours"]["cold"]) / theirs


def _fmt(value, digits=2) -> str:
    return "-" if value is None else f"{value:.{digits}f}"


def _quality_cells(q) -> str:
    if not q or not q.get("accepted"):
        return "- | - | -"
    return f"{q['length']:.2f} | {q['duration']:.2f} | {q['clearance']:.4f}"


def _peer_quality(peer, key):
    accepted = [q for q in peer[key] if q.get("accepted")]
    if not accepted:
        return None
    return {"accepted": True, **{m: _median(q[m] for q in accepted) for m in ("length", "duration", "clearance")}}


def _class_time(ours, outcome: str) -> str:
    times = [_median(o["cold"]) for o in ours if o["outcome"] == outcome]
    return f"{_median(times):.3f}" if times else "-"


def class_rows(rows, planner, limit) -> list[str]:
    lines = [f"| class | scenes | expected f / i / unlabelled | ours answered | ours correct | ours unverified "
             f"| ours wrong | ours median cold s, feasible / infeasible | {planner} answered "
             f"| {planner} median s (first solution) | {planner} unanswered: scenes, how long it ran |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    classes = list(dict.fromkeys(r["class"] for r in rows))
    for name in classes:
        part = [r for r in rows if r["class"] == name]
        expect = [r["expect"] for r in part]
        ours = [r["ours"] for r in part]
        answered = [o for o in ours if o["outcome"] in ("feasible", "infeasible")]
        peers = [r[planner] for r in part]
        peer_answered = sum(1 for p in peers if p["solved"])
        peer_times = [t for p in peers for t in _solved_times(p)]
        if any(r[planner]["solved"] for r in part if r["expect"] == "infeasible"):
            on_infeasible = "CLAIMED A PATH ON AN INFEASIBLE SCENE (see the table)"
        else:
            silent = [r for r in part if not r[planner]["solved"] and r[planner]["outcome"] != "not_run"]
            known = sum(r["expect"] == "infeasible" for r in silent)
            ran = [t for r in silent for t in r[planner]["times"]]
            on_infeasible = (f"{len(silent)} ({known} known infeasible); ran {_t(ran)} s each (limit {limit:g})"
                             if silent else "-")
            if any(r[planner]["outcome"] == "not_run" for r in part):
                on_infeasible += "; not run with joint limits"
        lines.append(
            f"| {name} | {len(part)} | {expect.count('feasible')} / {expect.count('infeasible')} / "
            f"{expect.count('')} | {len(answered)} | {sum(o['verdict'] == 'correct' for o in ours)} | "
            f"{sum(o['verdict'] == 'unverified' for o in ours)} | "
            f"{sum(o['verdict'] in ('wrong', 'contradicts label') for o in ours)} | "
            f"{_class_time(ours, 'feasible')} / {_class_time(ours, 'infeasible')} | "
            f"{peer_answered} of {len(part)} | {_fmt(_median(peer_times) if peer_times else None, 3)} | "
            f"{on_infeasible} |")
    return lines


def headline(run, args) -> list[str]:
    rows, planner, limit = run["rows"], args.planners[0], args.ompl_time
    vel, acc = run["timing"]
    lines = [f"- Peer: {ompl_peer.CONFIGURATION.format(planner=planner)}; time limit {limit:g} s, "
             f"ours the same budget, every path from either accepted by the independent checker."]
    both = [r for r in rows if _both_solved(r, planner)]
    if both:
        first = [_ratio(r, planner) for r in both]
        total = [_ratio(r, planner, total=True) for r in both]
        faster = [r["name"] for r, x in zip(both, first) if x > 1]
        lines.append(f"- Feasible scenes both solve every run ({len(both)}): our cold time is a median "
                     f"{_median(first):.2f} times {planner}'s first-solution time (range {min(first):.2f}-"
                     f"{max(first):.2f}); "
                     + (f"OMPL's first solution is faster on {len(faster)} of {len(both)}."
                        if faster else "ours is faster on all of them."))
        raw = [(r, r["ours"]["split"]["first_path"] / _median(_solved_times(r[planner])))
               for r in both if r["ours"].get("split")]
        if raw:
            behind = [r["name"] for r, x in raw if x > 1]
            lines.append(f"- Our search's first path (raw, as RRTConnect's first solution, before the polish and "
                         f"the verification every answer of ours gets): a median {_median(x for _, x in raw):.2f} "
                         f"times {planner}'s first-solution time; "
                         + (f"{planner} is faster on {len(behind)} of {len(raw)} ({', '.join(behind)}); where "
                            f"the time goes: 'Where our first answer's time goes' below."
                            if behind else "ours is faster on all of them."))
        slower_total = sum(x > 1 for x in total)
        lines.append(f"- Against {planner}'s solution plus simplifyMax: a median {_median(total):.2f} times its "
                     f"time (range {min(total):.2f}-{max(total):.2f}); "
                     + (f"OMPL with simplification is still faster on {slower_total} of {len(both)}."
                        if slower_total else "ours is faster on all of them."))
        durations = [(r["ours"]["quality"]["duration"], _peer_quality(r[planner], "simplified")["duration"])
                     for r in both]
        dr = [a / b for a, b in durations if b > 0]
        if dr:
            lines.append(f"- Path duration after our timing ({vel:g} rad/s, {acc:g} rad/s^2), ours over OMPL's "
                         f"simplified path: median {_median(dr):.2f} (range {min(dr):.2f}-{max(dr):.2f}).")
        motions = [r["ours"]["quality"]["motion"] / r["ours"]["quality"]["duration"] for r in rows
                   if r["ours"].get("quality", {}).get("motion") and (r["ours"]["quality"].get("corners") or {}).get("corners")]
        if motions:
            lines.append(f"- Our published motion (corners blended where certified) over the timing that stops at "
                         f"every corner of the same path, on the {len(motions)} scenes whose path has corners: median "
                         f"{_median(motions):.2f} (range {min(motions):.2f}-{max(motions):.2f}).")
        lengths = [(r["name"], r["ours"]["quality"]["length"] / _peer_quality(r[planner], "simplified")["length"])
                   for r in both if _peer_quality(r[planner], "simplified")["length"] > 0]
        if lengths:
            longer = [f"{name} {x:.2f}" for name, x in lengths if x > 1.0]
            lines.append(f"- Path length, ours over OMPL's simplified path: median {_median(x for _, x in lengths):.2f} "
                         f"(range {min(x for _, x in lengths):.2f}-{max(x for _, x in lengths):.2f}); "
                         + (f"longer on {len(longer)} of {len(lengths)}: {', '.join(longer)}."
                            if longer else "never longer."))
    only_ours = [r["name"] for r in rows if r["ours"]["outcome"] == "feasible" and not r[planner]["solved"]
                 and r[planner]["outcome"] != "not_run"]
    only_peer = [r["name"] for r in rows if r[planner]["solved"] and r["ours"]["outcome"] != "feasible"]
    if only_ours or only_peer:
        lines.append(f"- Paths only ours found: {len(only_ours)} scenes ({', '.join(only_ours) or 'none'}); "
                     f"paths only {planner} found: {len(only_peer)} ({', '.join(only_peer) or 'none'}).")
    infeasible = [r for r in rows if r["expect"] == "infeasible"]
    if infeasible:
        proved = [r for r in infeasible if r["ours"]["verdict"] == "correct"]
        times = [_median(r["ours"]["cold"]) for r in proved]
        lines.append(f"- Scenes known infeasible ({len(infeasible)}): ours proves {len(proved)}"
                     + (f", cold median {_median(times):.3f} s (max {max(times):.3f} s)" if times else "")
                     + f"; {planner} cannot answer any of them and runs to its {limit:g} s limit.")
    wrong = [r["name"] for r in rows if r["ours"]["verdict"] in ("wrong", "contradicts label")]
    undecided = [r["name"] for r in rows if r["ours"]["verdict"] == "unanswered"]
    if wrong:
        lines.append(f"- WRONG answers from our planner: {', '.join(wrong)}.")
    if undecided:
        lines.append(f"- Our planner did not decide: {', '.join(undecided)}.")
    mem = [m for m in run["memory"] if m.get("planner") == "ours" and "peak_mib" in m]
    if mem:
        lines.append("- Peak resident memory of one planning run (fresh process): "
                     + ", ".join(f"{m['n']}R {m['peak_mib']:.0f} MiB" for m in mem) + ".")
    return lines



def _plots(out: Path, rows, planner, limit) -> list[str]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figures = out / "figures"
    figures.mkdir(parents=True, exist_ok=True)
    family = [r for r in rows if r["name"].startswith("family_")]
    if min(sum(r["expect"] == kind for r in family) for kind in ("feasible", "infeasible")) < 2:
        return []  # a smoke run's few scenes make no curve
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), sharey=True)
    for ax, kind in zip(axes, ("feasible", "infeasible")):
        part = sorted((r for r in family if r["expect"] == kind), key=lambda r: r["n"])
        ns = [r["n"] for r in part]
        ax.plot(ns, [_median(r["ours"]["cold"]) for r in part], "o-", label="ours, cold")
        ax.plot(ns, [_median(r["ours"]["warm"]) for r in part], "o--", label="ours, warm")
        # a run that timed out is plotted at the time limit (an upper bound it never beat)
        ax.plot(ns, [_median(r[planner]["times"]) for r in part], "s-", label=f"OMPL {planner}, first solution")
        ax.plot(ns, [_median([t + s for t, s in zip(r[planner]["times"], r[planner]["simplify"])])
                     for r in part], "s:", label=f"OMPL {planner} + simplifyMax")
        ax.axhline(limit, color="grey", lw=0.8, ls=":")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("links n")
        ax.set_title(f"{kind} family (time limit {limit:g} s, dotted)")
    axes[0].set_ylabel("time to answer (s)")
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(figures / "bench_time_vs_n.png", dpi=110)
    plt.close(fig)
    return ["figures/bench_time_vs_n.png"]


def write(out: Path, run, args, readme: Path | None = None) -> None:
    rows, planner, limit = run["rows"], args.planners[0], args.ompl_time
    peers = args.planners
    vel, acc = run["timing"]
    command = ".venv/bin/python test/benchmarks/run_benchmarks.py" + (" --quick" if run["quick"] else "")
    lines = [
        "# Benchmarks",
        "",
        f"Generated by `{command}` (this file, `benchmarks.json` and `figures/bench_*.png` are "
        "rewritten by it, and the headline in the README; the paper figures in `figures/` by "
        "`fibration-figures docs/figures`). Do not edit by hand.",
        "",
        f"- Machine: {run['machine']}",
        f"- Whole run: {run['seconds']:.0f} s. Our planner: time budget {args.budget:g} s, {args.runs} cold runs "
        f"(a new planner each), each followed by one warm query (the same query again). OMPL: time limit "
        f"{limit:g} s per run, {args.runs} runs on scenes not known infeasible, 1 run on scenes known "
        f"infeasible (it can only time out there) or where one run timed out on a scene not known feasible. Arms of "
        f"more than 20 links: one run of each planner (one 100-link path takes the independent checker tens "
        f"of seconds). Grid BFS on the full T^n grid (N = "
        f"{run['grid_n']} per joint, the planner's fiber resolution) for n = 3 only.",
        f"- The peer: {ompl_peer.CONFIGURATION.format(planner=planner)}. Loading the compiled predicate "
        f"({run['numba_load_s']:.2f} s in this run) happens once before any timing.",
        "- Every trajectory, from every planner, was accepted by the independent checker "
        "(`test/oracles/independent_checker.py`: exact geometry, continuous motion, plus joint limits) before it "
        "counted; `rejected` marks one it refused. Our `infeasible` is `correct` only where the scene is "
        "known infeasible, `unverified` where it is unlabelled.",
        "- Times are wall-clock seconds, median (min-max) over runs. Ratios are our cold median over OMPL's "
        "median from this same run (below 1: ours is faster, above 1: OMPL is faster).",
        "",
        "## Headline",
        "",
    ] + headline(run, args) + [
        "",
        "## Per scene class",
        "",
        "Answered: a checked trajectory or a certificate. Correct: agrees with the scene's known answer "
        "(a checked trajectory is always correct). On unlabelled scenes an `infeasible` is unverified.",
        "",
    ] + class_rows(rows, planner, limit) + [
        "",
        "## Outcomes and times",
        "",
        "| scene | class | n | expected | ours | ours cold s | ours warm s | "
        + " | ".join(f"{p} | {p} first solution s | + simplifyMax s | ratio first | ratio +simplify" for p in peers)
        + " | grid BFS | grid s |",
        "| --- " * (9 + 5 * len(peers)) + "|",
    ]
    for r in rows:
        g = r["grid"]
        cells = []
        for p in peers:
            peer = r[p]
            total = _t(_total_times(peer)) if peer["solved"] else "-"
            cells.append(f"{peer['outcome']} | {_peer_time(peer, limit)} | {total} | "
                         f"{_fmt(_ratio(r, p))} | {_fmt(_ratio(r, p, total=True))}")
        lines.append(f"| {r['name']} | {r['class']} | {r['n']} | {r['expect'] or '-'} | {_ours_outcome(r['ours'])} | "
                     f"{_t(r['ours']['cold'])} | {_t(r['ours']['warm'])} | " + " | ".join(cells)
                     + f" | {g['outcome']} | {_t(g.get('times', []))} |")
    lines += [
        "",
        "## Where our first answer's time goes",
        "",
        f"Feasible scenes both solve, where {planner}'s first solution comes before our answer: our cold "
        "answer's median time (s) split into the search's first raw path (of it, the goal draws' Newton "
        "and any stage work), the polish (two alternative searches, retargets, shortcutting), densifying "
        "and the reference verification, and the rest (timing, the result).",
        "",
        f"| scene | n | ours cold | first path | of it goal draws | of it stages | polish | verify | rest "
        f"| {planner} first solution | {planner} + simplifyMax |",
        "| --- " * 11 + "|",
    ]
    behind = []
    for r in rows:
        ratio, parts = _ratio(r, peers[0]), r["ours"].get("split")
        if ratio is None or ratio <= 1 or not parts:
            continue
        behind.append((r, parts))
        lines.append(f"| {r['name']} | {r['n']} | {_median(r['ours']['cold']):.3f} | {parts['first_path']:.3f} | "
                     f"{parts['goal_draws']:.3f} | {parts['stages']:.3f} | {parts['polish']:.3f} | "
                     f"{parts['verify']:.3f} | {parts['rest']:.3f} | {_median(_solved_times(r[peers[0]])):.3f} | "
                     f"{_median(_total_times(r[peers[0]])):.3f} |")
    if behind:
        def share(key, within="total"):
            return _median(parts[key] / (_median(r["ours"]["cold"]) if within == "total" else parts[within])
                           for r, parts in behind)
        gaps = [_median(r["ours"]["cold"]) / _median(_solved_times(r[peers[0]])) for r, _ in behind]
        lines += ["", f"On these {len(behind)} scenes our answer takes a median {_median(gaps):.2f} times "
                  f"{peers[0]}'s first solution (up to {max(gaps):.2f}). Of our time, a median "
                  f"{100 * share('first_path'):.0f}% goes to the first path (of that, "
                  f"{100 * share('goal_draws', 'first_path'):.0f}% to the goal draws' Newton) and "
                  f"{100 * share('polish'):.0f}% to the polish, which buys the shorter path; "
                  f"{peers[0]}'s first solution is neither shortened nor verified under continuous motion."]
    lines += [
        "",
        "## Path quality",
        "",
        f"Length: sum over the path's steps of the largest joint change (rad), i.e. its duration at "
        f"1 rad/s. Duration: after the project's timing, `Trajectory.timed` with {vel:g} rad/s and "
        f"{acc:g} rad/s^2 per joint (s), which stops at every corner (the same timing for every "
        "planner's path); ours motion: the duration of the trajectory we publish, corners blended where "
        "certified (the independent checker accepted its cubic and quintic interpolation). Clearance: the smallest clearance the independent checker "
        "sampled along the motion (m; samples 2 mm of arm movement apart, so the true minimum is at most "
        "1 mm lower). OMPL: medians over its solved runs, the first solution and after simplifyMax.",
        "",
        "| scene | n | ours length | ours duration | ours clearance | ours motion | "
        + " | ".join(f"{p} first length | {p} first duration | {p} first clearance | "
                     f"{p} simplified length | {p} simplified duration | {p} simplified clearance" for p in peers)
        + " | grid length | grid duration | grid clearance |",
        "| --- " * (9 + 6 * len(peers)) + "|",
    ]
    for r in rows:
        if r["ours"].get("quality") is None and not any(r[p]["solved"] for p in peers):
            continue
        motion = (r["ours"].get("quality") or {}).get("motion")
        lines.append(f"| {r['name']} | {r['n']} | {_quality_cells(r['ours'].get('quality'))} | {_fmt(motion)} | "
                     + " | ".join(f"{_quality_cells(_peer_quality(r[p], 'first'))} | "
                                  f"{_quality_cells(_peer_quality(r[p], 'simplified'))}" for p in peers)
                     + f" | {_quality_cells(r['grid'].get('quality'))} |")
    lines += [
        "",
        "## Peak memory",
        "",
        "One planning run in a fresh interpreter (`run_benchmarks.py --memory-probe`); peak resident set "
        "(VmHWM) after the run, and before it (the interpreter with numpy, shapely, the planner "
        "and, for OMPL, the bindings and numba loaded).",
        "",
        "| scene | n | planner | outcome | run s | before MiB | peak MiB |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for m in run["memory"]:
        if "peak_mib" in m:
            lines.append(f"| {m['scene']} | {m['n']} | {m['planner']} | {m['outcome']} | {m['seconds']:.2f} | "
                         f"{m['before_mib']:.0f} | {m['peak_mib']:.0f} |")
        else:
            lines.append(f"| {m['scene']} | - | {m['planner']} | failed: {m.get('error', '')} | - | - | - |")
    plots = _plots(out, rows, planner, limit)
    lines += ["", "## Plots", ""] + [f"![{p}]({p})" for p in plots] + [
        "",
        "## How to read these numbers",
        "",
        "- OMPL here is as fast as a Python user can make it: its planner and simplifier run in C++, "
        "each state check is one compiled call (about 1-2 us with the binding's overhead), each motion "
        "check one compiled call. The earlier committed run used a peer that called shapely from Python "
        "for every state and checked motions state by state (about 50 us a state): that made OMPL look "
        "5-10 times slower than it is, and is gone.",
        f"- OMPL's motion checks sample states {1000 * ompl_peer.MOTION_STEP:g} mm of arm movement apart; they can "
        "miss a graze, which the independent checker then rejects. Our planner verifies each motion "
        "continuously.",
        "- `first solution` is SimpleSetup.solve() until the first path; `+ simplifyMax` adds "
        "PathSimplifier.simplifyMax on that path (MoveIt's default post-processing). Our time includes "
        "building the stages, searching, densifying and verifying the trajectory.",
        "- Infeasible scenes: OMPL has no way to say no; it runs to its time limit (or gives up at once "
        "where no goal configuration exists at all). Our answer there is a certificate.",
        "- OMPL PRM is not in the table: its solve() tests for a solution in a second thread, which calls "
        "the Python validity checker while the binding's solve() holds the GIL, and deadlocks. The PyPI "
        "bindings (2.0.1) have no multilevel planner (QRRT). Scenes with joint limits are not given to "
        "OMPL (its SO(2) joints have none).",
        "- Labels of the caged and cluttered classes: `test/benchmarks/scenes/labels.json` says what "
        "proved each (a whole-torus conservative grid, test/oracles/torus_oracle.py, when present; otherwise "
        "only a grid BFS path the checker accepts, and the rest stay unlabelled).",
        "",
        "## The OMPL problems in our format",
        "",
    ] + [f"- **{name}**: {note}" for name, note in scenes.MODEL_NOTES.items()] + [
        "- All: our model has no self-collision (links move in stacked planes) and continuous "
        "joints, so these are relaxations of OMPL's originals; every planner in this table plans "
        "on the same relaxed model, so the comparison among them is like for like.",
        "",
    ]
    (out / "benchmarks.md").write_text("\n".join(lines))
    if readme is not None:
        _update_readme(readme, headline(run, args), run)


def _update_readme(readme: Path, lines, run) -> None:
    text = readme.read_text()
    if README_BEGIN not in text or README_END not in text:
        raise SystemExit(f"{readme} lacks the {README_BEGIN} / {README_END} markers")
    body = "\n".join([f"Headline of the committed run ({run['seconds']:.0f} s; numbers move between runs on a "
                      "shared machine, the ratios are from one run; every table in "
                      "[`docs/benchmarks.md`](docs/benchmarks.md)):", "", *lines])
    pattern = re.compile(re.escape(README_BEGIN) + ".*?" + re.escape(README_END), re.S)
    readme.write_text(pattern.sub(lambda _: f"{README_BEGIN}\n{body}\n{README_END}", text))
