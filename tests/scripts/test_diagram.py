#!/usr/bin/python3
"""test_diagram: scripts/diagram.py on a synthetic sweep (point directories with hand-made JSON
files, no simulation), checked against means and standard errors computed here with the
statistics module; then figures.py --diagram on the table it wrote.

The synthetic sweep: (delta, X_S) = (0.15, 0.1) with three seeds, the second transition in seeds
1 and 3 only, Z~_SS missing in one seed; (0.15, 0.2) with two seeds and no second transition;
(0.41, 0.3) with one seed; the same (0.15, 0.1) at another N; X_S = 0 runs at two deltas, one
seed run at both; and points that must be left out (failed, running, no transitions.json).

Usage: test_diagram.py [BIN_DIR]   (with jamlines there, figures needing the Furnas model are
checked too). Exit status 77 (ctest SKIP_RETURN_CODE) when numpy or matplotlib is missing."""

import json
import math
import os
import random
import shutil
import statistics
import subprocess
import sys
import tempfile

SKIP = 77
HERE = os.path.dirname(os.path.abspath(__file__))
SCRIPTS = os.path.join(os.path.dirname(os.path.dirname(HERE)), "scripts")

try:
    import matplotlib  # noqa: F401
    import numpy  # noqa: F401
except ImportError as e:
    print(f"test_diagram: skipped: {e} (Debian's python3-numpy, python3-matplotlib)")
    sys.exit(SKIP)

sys.path.insert(0, SCRIPTS)
from jamlines_py.tables import read_table  # noqa: E402

FAILURES = []
AT = ["phi_tilde", "phi_tilde_L", "phi_tilde_S", "Z", "Z_tilde", "Z_tilde_LL", "Z_tilde_LS", "Z_tilde_SS",
      "Z_tilde_SL", "n_L", "n_S", "alpha_LL", "alpha_LS", "alpha_SS"]
KP = ["K", "K_L", "K_S", "K_LL", "K_SS", "K_LS"]


def check(cond, what):
    if not cond:
        FAILURES.append(what)
        print(f"FAIL: {what}", flush=True)
    return cond


def close(a, b, rel=1e-6):
    if isinstance(b, float) and math.isnan(b):
        return isinstance(a, float) and math.isnan(a)
    return a is not None and math.isfinite(a) and abs(a - b) <= rel * max(1.0, abs(b))


def write_json(path, obj):
    with open(path, "w") as f:
        json.dump(obj, f)


def counts(n, delta, xs):
    """N_L, N_S as the producer rounds them (docs/conventions.md §1)."""
    d3 = delta ** 3
    nl = int(math.floor(n * (1 - xs) * d3 / ((1 - xs) * d3 + xs) + 0.5)) if xs < 1 else 0
    return nl, n - nl


def transition(v):
    return {"species": "L", "phi_J": v["phi_J"], "peak": {"height": 10.0, "fwhm": 0.002, "significance": 20.0,
                                                          "at_edge": bool(v.get("edge"))},
            "energy_ratio": {"E_kin_over_E_pot": 1e-4},
            "at_transition": {q: (None if v[q] is None else {"value": v[q]}) for q in AT}}


def make_point(root, delta, xs, seed, n, vals, status="ok", files=True, transitions=True):
    """vals: {1: {...}, 2: {...} or None, 'a': float}; writes a point directory as sweep.py leaves it."""
    d = os.path.join(root, f"delta{delta:g}_xs{xs:g}_seed{seed}")
    os.makedirs(d)
    write_json(os.path.join(d, "point.json"), {"delta": delta, "x_s_requested": xs, "seed": seed, "n": n,
                                               "time_scale": 1.0, "produce_args": []})
    if status is None:
        return d
    write_json(os.path.join(d, "status.json"), {"status": status, "error": None if status == "ok" else "boom",
                                                "wall_s": 1.0})
    if not files:
        return d
    nl, ns = counts(n, delta, xs)
    with open(os.path.join(d, "series.tsv"), "w") as f:
        f.write("# synthetic\nphase\tphi\tN_L\tN_S\nunloading\t0.7\t%d\t%d\n" % (nl, ns))
    if transitions:
        write_json(os.path.join(d, "transitions.json"),
                   {"branch": {"phi_min": 0.60, "phi_max": 0.95}, "first": transition(vals[1]),
                    "second": transition(vals[2]) if vals[2] else None})
    write_json(os.path.join(d, "fit_P.json"), {"chosen": {"n": 10, "fit": {"status": "converged", "phi_J": 0.7,
                                                                            "a": vals["a"], "P0": 1.0}}})
    trs = []
    for t, name in ((1, "first"), (2, "second")):
        v = vals[t]
        if not v:
            continue
        parts = []
        for k in KP:
            p = {"name": k, "K": v[k], "error": 0.01}
            if k in ("K_L", "K_S"):
                p["fit"] = {"a": v["a_" + k]}
            parts.append(p)
        trs.append({"transition": name, "phi_eval": v["phi_J"] + 0.01, "parts": parts})
    write_json(os.path.join(d, "modulus.json"), {"transitions": trs})
    return d


def values(rng, phi_j):
    v = {q: rng.uniform(0.0, 8.0) for q in AT}
    v.update({k: rng.uniform(0.1, 1.0) for k in KP})
    v.update({"phi_J": phi_j + rng.uniform(-0.01, 0.01), "a_K_L": rng.uniform(1, 1.5), "a_K_S": rng.uniform(1, 2)})
    return v


def expect(vs, key):
    """(mean, sem, n) over the seeds' values, computed with the statistics module."""
    x = [v[key] for v in vs if v is not None and v.get(key) is not None]
    if not x:
        return math.nan, math.nan, 0
    return statistics.mean(x), (statistics.stdev(x) / math.sqrt(len(x)) if len(x) > 1 else math.nan), len(x)


def find_rows(t, delta, xs, n, tr):
    return [i for i in range(len(t)) if t["delta"][i] == delta and t["xs"][i] == xs and t["N"][i] == n
            and t["transition"][i] == tr]


def main():
    bin_dir = sys.argv[1] if len(sys.argv) > 1 else None
    rng = random.Random(20240523)
    tmp = tempfile.mkdtemp(prefix="jamlines-test-diagram-")
    try:
        sweep = os.path.join(tmp, "sweep")
        other = os.path.join(tmp, "sweep6000")  # a second sweep directory (another N)
        os.makedirs(sweep)
        os.makedirs(other)
        truth = {}
        # (0.15, 0.1): second transition in seeds 1 and 3 only; Z~_SS missing in seed 2's first transition.
        for seed in (1, 2, 3):
            v = {1: values(rng, 0.74), 2: values(rng, 0.86) if seed != 2 else None, "a": rng.uniform(1, 1.4)}
            if seed == 2:
                v[1]["Z_tilde_SS"] = None
            if seed == 3:
                v[2]["phi_J"] = 0.947  # within 0.005 of the branch's top: flagged
            truth[(0.15, 0.1, 100, seed)] = v
            make_point(sweep, 0.15, 0.1, seed, 100, v)
        # (0.15, 0.2): two seeds, no second transition.
        for seed in (1, 2):
            v = {1: values(rng, 0.78), 2: None, "a": rng.uniform(1, 1.4)}
            truth[(0.15, 0.2, 100, seed)] = v
            make_point(sweep, 0.15, 0.2, seed, 100, v)
        # (0.41, 0.3): one seed (sem must be NA, not 0).
        v = {1: values(rng, 0.70), 2: None, "a": rng.uniform(1, 1.4)}
        truth[(0.41, 0.3, 100, 1)] = v
        make_point(sweep, 0.41, 0.3, 1, 100, v)
        # The same (0.15, 0.1) at N = 300 in the other sweep directory: its own group.
        v = {1: values(rng, 0.74), 2: values(rng, 0.86), "a": rng.uniform(1, 1.4)}
        truth[(0.15, 0.1, 300, 1)] = v
        make_point(other, 0.15, 0.1, 1, 300, v)
        # X_S = 0: seed 1 at delta 0.15 and 0.41 (the same run: used once), seed 2 at delta 0.41.
        mono = {}
        for delta, seed in ((0.15, 1), (0.41, 1), (0.41, 2)):
            if seed not in mono:
                mono[seed] = {1: values(rng, 0.64), 2: None, "a": rng.uniform(1, 1.4)}
            make_point(sweep, delta, 0.0, seed, 100, mono[seed])
        # To be left out.
        make_point(sweep, 0.15, 0.3, 1, 100, None, status="failed", files=False)
        make_point(sweep, 0.15, 0.3, 2, 100, None, status=None)
        make_point(sweep, 0.15, 0.3, 3, 100, truth[(0.15, 0.2, 100, 1)], transitions=False)

        out, summ = os.path.join(tmp, "diagram.tsv"), os.path.join(tmp, "diagram_summary.tsv")
        p = subprocess.run([sys.executable, os.path.join(SCRIPTS, "diagram.py"), sweep, other, "--out", out,
                            "--summary", summ], capture_output=True, text=True)
        print(p.stderr.strip())
        if not check(p.returncode == 0, f"diagram.py exits 0 ({p.stderr.strip()[-300:]})"):
            return 1
        t = read_table(out)
        head = "\n".join(t.comments)
        check("made by: scripts/diagram.py" in head and "commit: " in head, "header: command and commit")
        for name in ("delta0.15_xs0.3_seed1", "delta0.15_xs0.3_seed2", "delta0.15_xs0.3_seed3"):
            check(any(name in c and c.startswith("left out") for c in t.comments), f"header lists {name} as left out")
        check(any("delta0.41_xs0_seed1" in c and "same run" in c for c in t.comments),
              "the X_S = 0 seed run at two deltas is used once")
        for col in ("delta", "xs", "transition", "n_seeds", "n_found", "N"):
            check(t.has(col), f"column {col}")
        for q in ("phi_J", "phi_tilde_J", "phi_tilde_L", "phi_tilde_S", "Z_tilde", "Z_tilde_LL", "Z_tilde_LS",
                  "Z_tilde_SS", "Z_tilde_SL", "alpha_LL", "alpha_LS", "alpha_SS", "a", "K", "K_L", "K_S"):
            check(t.has(q + "_mean") and t.has(q + "_sem"), f"columns {q}_mean, {q}_sem")
        for c in t.names:
            check(any(x.strip().startswith(c + ":") for x in t.comments), f"column {c} documented in the header")

        # Rows: (0.15, 0.1, 100) x 2, (0.15, 0.2) x 1, (0.41, 0.3) x 1, N = 300 x 2, X_S = 0 under both deltas.
        check(len(t) == 8, f"8 rows ({len(t)})")
        check(not find_rows(t, 0.15, 0.2, 100, 2), "no transition-2 row where no seed has one")
        names = {"phi_J": "phi_J", "phi_tilde_J": "phi_tilde", "Z_tilde_SS": "Z_tilde_SS", "alpha_LS": "alpha_LS",
                 "K": "K", "K_L": "K_L", "K_S": "K_S", "a_fit_K_S": "a_K_S", "n_S": "n_S"}
        for (delta, xs, n, seeds) in ((0.15, 0.1, 100, (1, 2, 3)), (0.15, 0.2, 100, (1, 2)), (0.41, 0.3, 100, (1,)),
                                      (0.15, 0.1, 300, (1,))):
            for tr in (1, 2):
                vs = [truth[(delta, xs, n, s)][tr] for s in seeds]
                rows = find_rows(t, delta, xs, n, tr)
                found = [s for s, v in zip(seeds, vs) if v is not None]
                if not found:
                    continue
                if not check(len(rows) == 1, f"one row for {(delta, xs, n, tr)}"):
                    continue
                i = rows[0]
                check(t["n_seeds"][i] == len(seeds), f"{(delta, xs, n, tr)}: n_seeds = {len(seeds)}")
                check(t["n_found"][i] == len(found), f"{(delta, xs, n, tr)}: n_found = {len(found)} "
                                                     f"({t['n_found'][i]})")
                sf = t["seeds_found"][i]
                sf = str(int(sf)) if not isinstance(sf, str) else sf
                check(sf == ",".join(map(str, found)), f"{(delta, xs, n, tr)}: seeds_found {found} ({sf})")
                nl, ns = counts(n, delta, xs)
                check(t["N_L"][i] == nl and t["N_S"][i] == ns, f"{(delta, xs, n, tr)}: N_L, N_S")
                check(close(t["xs_realised"][i], ns * delta ** 3 / (nl + ns * delta ** 3)), "realised X_S")
                for col, key in names.items():
                    m, s, k = expect(vs, key)
                    check(close(t[col + "_mean"][i], m), f"{(delta, xs, n, tr)}: {col}_mean {t[col + '_mean'][i]} "
                                                         f"= {m}")
                    check(close(t[col + "_sem"][i], s), f"{(delta, xs, n, tr)}: {col}_sem {t[col + '_sem'][i]} "
                                                        f"= {s}")
                    check(t[col + "_n"][i] == k, f"{(delta, xs, n, tr)}: {col}_n = {k}")
                m, s, _ = expect([truth[(delta, xs, n, sd)] for sd in seeds], "a")
                if tr == 1:
                    check(close(t["a_mean"][i], m) and close(t["a_sem"][i], s), f"{(delta, xs, n)}: a mean, sem")
                else:
                    check(math.isnan(t["a_mean"][i]), "a is NA at the second transition")
        i = find_rows(t, 0.15, 0.1, 100, 1)[0]
        check(t["n_found_second"][i] == 2, "the first-transition row says 2 seeds have a second transition")
        check(t["Z_tilde_SS_n"][i] == 2, "a quantity missing in one seed counts 2 seeds")
        check(t["n_at_edge"][i] == 0, "no first transition at the branch's edge")
        check(t["n_at_edge"][find_rows(t, 0.15, 0.1, 100, 2)[0]] == 1, "one second transition at the branch's edge")
        i = find_rows(t, 0.41, 0.3, 100, 1)[0]
        check(math.isnan(t["phi_J_sem"][i]) and math.isnan(t["K_sem"][i]), "one seed: sem is NA, not 0")
        # X_S = 0: seeds 1, 2 pooled, under delta 0.15 and 0.41.
        for delta in (0.15, 0.41):
            r = find_rows(t, delta, 0.0, 100, 1)
            if check(len(r) == 1, f"X_S = 0 row under delta {delta}"):
                i = r[0]
                m, s, _ = expect([mono[1][1], mono[2][1]], "phi_J")
                check(t["n_seeds"][i] == 2 and t["mono_shared"][i] == 1, f"X_S = 0 under {delta}: 2 seeds, shared")
                check(close(t["phi_J_mean"][i], m) and close(t["phi_J_sem"][i], s), f"X_S = 0 under {delta}: phi_J")

        # Summary: at delta 0.15, N = 100 the share of seeds with a second transition is 0 (X_S = 0),
        # 2/3 (0.1), 0 (0.2): X_S^o at 0.5/(2/3) x 0.1 = 0.075, X_S* at 0.1 + (1/6)/(2/3) x 0.1 = 0.125.
        s = read_table(summ)
        got = {(s["delta"][i], s["N"][i], s["quantity"][i]): i for i in range(len(s))}
        i = got.get((0.15, 100, "X_S_o"))
        check(i is not None and close(s["value"][i], 0.075, 1e-4) and close(s["err_grid"][i], 0.05, 1e-4)
              and s["status"][i] == "bracketed", "X_S^o = 0.075 +- 0.05 at delta 0.15")
        i = got.get((0.15, 100, "X_S_star"))
        check(i is not None and close(s["value"][i], 0.125, 1e-4) and close(s["err_grid"][i], 0.05, 1e-4),
              "X_S* = 0.125 +- 0.05 at delta 0.15")
        # The seed error of the crossing: f = 2/3 of 3 seeds has sem sqrt(f(1-f)/2), f = 0 has 0.
        sf = math.sqrt((2 / 3) * (1 / 3) / 2)
        g = 0.1
        es = g / (2 / 3) ** 2 * abs(0.5 - 0) * sf
        check(i is not None and close(s["err_seeds"][i], es, 1e-3), f"X_S* seed error {es:.4g}")
        i = got.get((0.41, 100, "X_S_star"))
        check(i is not None and s["status"][i] == "none", "no second line at delta 0.41")
        i = got.get((0.15, 300, "X_S_star"))
        check(i is not None and s["status"][i] == "bound", "N = 300: the line reaches the grid's end: a bound")
        # The largest phi_J on the first line at delta 0.15, N = 100 among X_S = 0, 0.1, 0.2.
        pts = {0.0: expect([mono[1][1], mono[2][1]], "phi_J")[0],
               0.1: expect([truth[(0.15, 0.1, 100, sd)][1] for sd in (1, 2, 3)], "phi_J")[0],
               0.2: expect([truth[(0.15, 0.2, 100, sd)][1] for sd in (1, 2)], "phi_J")[0]}
        xmax = max(pts, key=pts.get)
        i = got.get((0.15, 100, "x_s_at_phi_J_max_1"))
        check(i is not None and close(s["value"][i], xmax), f"X_S of the largest phi_J: {xmax}")
        i = got.get((0.15, 100, "phi_J_max_1"))
        check(i is not None and close(s["value"][i], pts[xmax]), "the largest phi_J")

        # figures.py --diagram on it: every figure from the table, the plotted numbers equal to it.
        fo = os.path.join(tmp, "figures")
        args = [sys.executable, os.path.join(SCRIPTS, "figures.py"), "--diagram", out, "--out", fo, "--dpi", "50",
                "--only", "5,7,8,9,11,12,14"]
        have_bin = bin_dir and os.access(os.path.join(bin_dir, "jamlines"), os.X_OK)
        p = subprocess.run(args + (["--bin", bin_dir] if have_bin else ["--bin", os.path.join(tmp, "nobin")]),
                           capture_output=True, text=True)
        check(p.returncode == 0, f"figures.py --diagram exits 0 ({p.stderr.strip()[-400:]})")
        stems = ["fig08_partial_jamming_density", "fig09_partial_contact_numbers", "fig11_species_modulus_lines",
                 "fig12_bulk_modulus_xs", "fig14_contact_type_modulus_xs"]
        if have_bin:
            stems += ["fig05_jamming_density", "fig07_jamming_density_nonrattlers"]
        for stem in stems:
            ok = os.path.exists(os.path.join(fo, stem + ".png")) and os.path.exists(os.path.join(fo, stem + ".tsv"))
            check(ok, f"{stem}: PNG and TSV")
        f12 = read_table(os.path.join(fo, "fig12_bulk_modulus_xs.tsv"))
        i = find_rows(t, 0.15, 0.1, 100, 2)[0]
        j = [k for k in range(len(f12)) if f12["delta"][k] == 0.15 and f12["xs"][k] == 0.1 and f12["N"][k] == 100]
        check(len(j) == 1 and close(f12["K_2"][j[0]], t["K_mean"][i]) and close(f12["K_2_sem"][j[0]], t["K_sem"][i]),
              "Fig. 12 plots the diagram's K and its sem")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    if FAILURES:
        print(f"test_diagram: {len(FAILURES)} checks failed")
        return 1
    print("test_diagram: all checks passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
