#!/usr/bin/python3
"""step_profile: the table of bench/producer/step_profile.sh from its raw profiles.

Usage: step_profile.py WORKDIR REPEAT

WORKDIR holds profile_t{1,2}_r{1..REPEAT}.txt (written by the patched jamlines-produce,
step_profile.patch: one line per step and thread of Dynamics::advance's parallel region,
then a #summary line) and wall_t*_r*.txt (/usr/bin/time's elapsed seconds). For each thread
count the fastest run is shown: seconds per part, per thread, and the 1-thread time over
the mean of the 2-thread run's two threads (2 where a part's work halves at the same speed);
then how the 2-thread run's waits for the other's forces are spread over its steps, and the
cap (below).
"""
import os
import sys

import numpy as np

# Columns of a profile line: thread step t0 t1 t2 ta tb tc t3 wait near_build.
T, K, T0, T1, T2, TA, TB, TC, T3, WAIT, NB = range(11)


def load(path):
    rows, summary = [], {}
    with open(path) as f:
        for line in f:
            if line.startswith("#summary"):
                v = line.split()[1:]
                summary = {v[i]: float(v[i + 1]) for i in range(0, len(v) - 1, 2)}
            elif not line.startswith("#") and line.strip():
                rows.append([float(x) for x in line.split()])
    if not rows or not summary:
        sys.exit(f"step_profile.py: {path}: no steps or no #summary line (did the run finish?)")
    return np.array(rows), summary


def parts(d, tid):
    """Seconds per part of thread tid's recorded steps."""
    x = d[d[:, T] == tid]
    nb = x[:, NB] == 1
    return {
        "drift and ghost drift": float(np.sum(x[:, T1] - x[:, T0] - x[:, WAIT])),
        "wait for the other's forces": float(np.sum(x[:, WAIT])),
        "barrier and plan": float(np.sum(x[:, T2] - x[:, T1])),
        "near-list builds": float(np.sum((x[:, TA] - x[:, T2])[nb])),
        "pair loop": float(np.sum(x[:, TB] - x[:, TA])),
        "exported forces": float(np.sum(x[:, TC] - x[:, TB])),
        "kick (and next drift)": float(np.sum(x[:, T3] - x[:, TC])),
    }, len(x), int(nb.sum())


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    work, repeat = sys.argv[1], int(sys.argv[2])
    best = {}
    for t in (1, 2):
        runs = []
        for r in range(1, repeat + 1):
            with open(os.path.join(work, f"wall_t{t}_r{r}.txt")) as f:
                wall = float(f.read().split()[-1])
            runs.append((wall, r))
        wall, r = min(runs)
        d, s = load(os.path.join(work, f"profile_t{t}_r{r}.txt"))
        best[t] = (wall, r, d, s, [w for w, _ in runs])
    rows = {}
    info = []
    for t in (1, 2):
        wall, r, d, s, walls = best[t]
        per_thread = []
        for tid in range(t):
            p, steps, nbuilds = parts(d, tid)
            p["list builds (serial part and search)"] = s["build_list_s"]
            p["steps ending a region (build or exact test)"] = s["open_forces_s"] + s["exact_s"]
            per_thread.append(p)
        # The rest of the wall time: start-up, output, trace, region set-up (thread 0).
        inside = sum(per_thread[0].values())
        per_thread[0]["the rest (start, output, trace)"] = wall - inside
        for tid in range(1, t):
            per_thread[tid]["the rest (start, output, trace)"] = float("nan")
        for name in per_thread[0]:
            rows.setdefault(name, {})[t] = [p[name] for p in per_thread]
        info.append(f"{t} thread(s): fastest of {len(walls)} runs {wall:.2f} s (all: {', '.join(f'{w:.2f}' for w in walls)}); "
                    f"{steps} steps in the parallel regions, {nbuilds} near-list builds there, "
                    f"{int(s['list_builds'])} list builds")
    print("\n".join(info))
    print()
    print("| part | 1T (s) | 2T thread 0 (s) | 2T thread 1 (s) | 1T / 2T mean |")
    print("|---|---|---|---|---|")
    total1 = best[1][0]
    total2 = best[2][0]
    for name, v in rows.items():
        one = v[1][0]
        a, b = v[2]
        shared = name.startswith("list builds") or name.startswith("steps ending") or name.startswith("the rest")
        mean2 = a if shared else (a + b) / 2.0
        cells = [f"{one:.3f}", f"{a:.3f}", "(one timer)" if shared else f"{b:.3f}",
                 f"{one / mean2:.2f}" if mean2 > 0 else "-"]
        print(f"| {name} | " + " | ".join(cells) + " |")
    print(f"| **wall** | {total1:.3f} | {total2:.3f} | | {total1 / total2:.2f} |")
    # The cap: the 2-thread wall time if every part halved exactly but the pair loop (as
    # measured: the pairs across the domains' boundary are computed on both sides) and the
    # serial rest (as on 1 thread), and the parts only 2 threads have cost nothing.
    pair2 = sum(rows["pair loop"][2]) / 2.0
    rest1 = rows["the rest (start, output, trace)"][1][0]
    halved = sum(v[1][0] for name, v in rows.items() if name not in ("pair loop", "the rest (start, output, trace)"))
    bound = pair2 + halved / 2.0 + rest1
    # How the 2-thread run's waits for the other thread's forces are spread over its steps:
    # many short waits (the threads' steps differing by a few us) could be absorbed by a
    # thread running ahead of the other by part of a step; a few long ones (a core taken away
    # by the machine's scheduler) could not.
    d2 = best[2][2]
    print()
    for tid in range(2):
        w = d2[d2[:, T] == tid][:, WAIT] * 1e6
        if len(w) == 0 or w.sum() <= 0:
            continue
        top = np.sort(w)[::-1]
        k = max(1, len(w) // 100)
        print(f"Waits of 2T thread {tid}: {w.mean():.2f} us a step (median {np.median(w):.2f}, 90 % {np.percentile(w, 90):.2f}, "
              f"99 % {np.percentile(w, 99):.1f}, longest {top[0]:.0f}); the 1 % longest hold {100 * top[:k].sum() / w.sum():.0f} % "
              f"of the wait, the 10 % longest {100 * top[:max(1, len(w) // 10)].sum() / w.sum():.0f} %.")
    print()
    print(f"Cap: with every other part halved exactly and nothing spent on the 2-thread parts, "
          f"2 threads would take {bound:.3f} s, {total1 / bound:.2f}x the 1-thread run; "
          f"lost against that: {total2 - bound:.3f} s.")


if __name__ == "__main__":
    main()
