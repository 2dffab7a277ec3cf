#!/usr/bin/python3
"""speed_vs_error.py: what every shortcut of the protocol costs in accuracy, per scene, from
the paper's settings one knob at a time; resumable in chunks. Never run by the tests.

    bench/accuracy/speed_vs_error.py plan             # the grid, what is done, the cost left
    bench/accuracy/speed_vs_error.py run --hours 2    # run pending settings, cheapest first
    bench/accuracy/speed_vs_error.py table            # data/accuracy/speed_vs_error.tsv + PNGs

Scenes: monodisperse; delta = 0.41, X_S = 0.3; delta = 0.15, X_S = 0.1 (two transitions);
delta = 0.15, X_S = 0.3. Base: N = 2000, --time-scale 1, --dt-factor 50, dphi = 1e-3, the
DEM protocol (the paper's). Knobs, one at a time: --time-scale, --dt-factor, N, the snapshot
spacing (by thinning the frames of the base runs: no new runs), the protocol
(quasistatic), and --loading-fraction (a fast loading half, the unloading at the paper's
rate: the transitions are read on unloading, so this spends the time where it matters). Seeds: 5 for the monodisperse and delta = 0.41 scenes, 3 for delta = 0.15
and at N = 6000. Each setting is one `scripts/sweep.py` directory under --work (the base
one is shared with the paper campaign, runs/paper), so a setting whose points are done is
never run again and an interrupted producer resumes from its checkpoint.

`run --hours H` starts settings (cheapest first by the cost model) while the estimated
cost of the next one fits in what is left of H core-hours, so a sitting ends on time;
run it again to go on. `table` writes the long table (one row per scene, knob, value and
quantity: mean and standard error over seeds, the reference, the systematic error) and
one PNG per scene: |error| against CPU seconds per run, the Pareto front marked.
Reference: the quasi-static protocol where it has run, else the slowest DEM setting
(--time-scale 3); the table names which.
"""

import argparse
import math
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, os.path.join(ROOT, "scripts"))
from jamlines_py.pipeline import RunFiles, StageError, analyse  # noqa: E402
from jamlines_py.sweeprow import columns, row as sweep_row  # noqa: E402
from jamlines_py.tables import read_table, write_table  # noqa: E402
from jamlines_py.tools import Tools, read_json  # noqa: E402

SCENES = {  # name: (delta, X_S, seeds)
    "mono": (1.0, 0.0, 5),
    "d0.41_xs0.3": (0.41, 0.3, 5),
    "d0.15_xs0.1": (0.15, 0.1, 3),
    "d0.15_xs0.3": (0.15, 0.3, 3),
}
BASE = {"time_scale": 1.0, "dt_factor": 50.0, "n": 2000, "protocol": "dem", "dphi": 1e-3, "loading_fraction": 1.0}
KNOBS = {
    "time_scale": [0.03, 0.1, 0.3, 1.0, 3.0],
    "dt_factor": [10.0, 20.0, 50.0, 100.0],
    "n": [500, 1000, 2000, 6000],
    "dphi": [1e-3, 2e-3, 5e-3],
    "protocol": ["dem", "quasistatic"],
    # The protocol of this study's design: the loading half of the cycle faster, the
    # unloading half (where the transitions are read) at the paper's rate.
    "loading_fraction": [0.1, 0.3, 1.0],
    # The two knobs that cost nothing in accuracy on their own, together.
    "combined": ["dt10_load0.1"],
}
COMBINED = {"dt10_load0.1": {"dt_factor": 10.0, "loading_fraction": 0.1}}
# The costliest settings are run on the two-transition scene only, to keep the grid near
# ten core-hours: delta = 0.15 at X_S = 0.3 gets the cheap side of each knob.
# N = 500 cannot be run at delta = 0.15 (15 large particles at X_S = 0.1, 4 at X_S = 0.3),
# nor N = 1000 at X_S = 0.3 (8): the box at phimax is narrower than twice the contact
# cutoff, which the producer refuses (minimum image).
SKIP = {("d0.15_xs0.3", "time_scale", 3.0), ("d0.15_xs0.3", "n", 6000), ("d0.15_xs0.3", "dt_factor", 100.0),
        ("d0.15_xs0.1", "dt_factor", 100.0), ("d0.15_xs0.1", "n", 500), ("d0.15_xs0.3", "n", 500),
        ("d0.15_xs0.3", "n", 1000)}
# Quantities, from sweep.tsv columns (or the series, for P at phi_J + 0.02).
QUANTITIES = {
    "phi_J": ("phi_J_1", "dimensionless", 0.002),
    "phi_J2": ("phi_J_2", "dimensionless", 0.002),
    "phi_tilde_J": ("phi_tilde_1", "dimensionless", 0.01),
    "Z_tilde_J": ("Z_tilde_1", "dimensionless", 0.1),
    "a": ("a", "dimensionless", None),
    "K": ("K_1", "kappa_n / (2 r_L)", "5%"),
    "P_002": (None, "kappa_n / (2 r_L)", None),
}
# Core-seconds of one N = 2000 run at the base settings, by delta (bench/results/
# cost_per_point.tsv, one thread; the model scales it by N, time-scale and dt-factor).
BASE_COST = {1.0: 21.0, 0.41: 73.0, 0.15: 300.0}
QS_COST = {1.0: 100.0, 0.41: 200.0, 0.15: 350.0}  # bench/results/quasistatic_acceptance.tsv (0.41: a guess)


def setting_of(knob, value):
    s = dict(BASE)
    s.update(COMBINED[value] if knob == "combined" else {knob: value})
    return s


def is_base(s):
    return all(s[k] == BASE[k] for k in ("time_scale", "dt_factor", "n", "protocol", "loading_fraction"))


def setting_dir(work, scene, s):
    """The sweep directory of a setting (dphi thins the base runs: the base directory)."""
    if is_base(s):
        return os.path.join(work, "paper")
    tag = f"n{s['n']}_ts{s['time_scale']:g}_dt{s['dt_factor']:g}_{s['protocol']}"
    if s["loading_fraction"] != 1.0:
        tag += f"_load{s['loading_fraction']:g}"
    return os.path.join(work, "accuracy", scene, tag)


def seeds_of(scene, s):
    n = SCENES[scene][2]
    return 3 if s["n"] >= 6000 else n


def cost(scene, s):
    """Estimated core-seconds of one run of the setting."""
    delta = SCENES[scene][0]
    if s["protocol"] == "quasistatic":
        return QS_COST[delta] * s["n"] / 2000
    # The cycle is ~85 % of the base run's steps, half of it loading.
    cycle = 0.5 * 0.85 * (1.0 - s["loading_fraction"])
    return BASE_COST[delta] * s["n"] / 2000 * s["time_scale"] * s["dt_factor"] / 50.0 * (1.0 - cycle)


def settings():
    """Every (scene, knob, value, setting), the base listed once per knob."""
    for scene in SCENES:
        for knob, values in KNOBS.items():
            for v in values:
                if (scene, knob, v) not in SKIP:
                    yield scene, knob, v, setting_of(knob, v)


def point_name(delta, xs, seed):
    return f"delta{delta:g}_xs{xs:g}_seed{seed}"


def done_seeds(work, scene, s):
    delta, xs, _ = SCENES[scene]
    d = setting_dir(work, scene, s)
    out = []
    for seed in range(1, seeds_of(scene, s) + 1):
        st = os.path.join(d, point_name(delta, xs, seed), "status.json")
        if os.path.exists(st) and '"ok"' in open(st).read():
            out.append(seed)
    return out


def unique_runs(work):
    """The distinct sweep settings (thinning and the shared base make no new runs)."""
    seen = {}
    for scene, knob, v, s in settings():
        if knob == "dphi":
            continue
        key = (scene, setting_dir(work, scene, s))
        seen.setdefault(key, (scene, s))
    return list(seen.values())


def plan(a):
    total = left = 0.0
    for scene, s in sorted(unique_runs(a.work), key=lambda x: cost(*x)):
        n = seeds_of(scene, s)
        done = len(done_seeds(a.work, scene, s))
        c = cost(scene, s)
        total += n * c
        left += (n - done) * c
        print(f"{scene:12s} n={s['n']:<5d} ts={s['time_scale']:<5g} dt={s['dt_factor']:<4g} {s['protocol']:11s} "
              f"seeds {done}/{n}  ~{c / 60:.1f} core-min a run")
    print(f"grid: ~{total / 3600:.1f} core-hours in all, ~{left / 3600:.1f} left")
    return 0


def sweep(a, scene, s):
    delta, xs, _ = SCENES[scene]
    n = seeds_of(scene, s)
    cmd = ["/usr/bin/python3", os.path.join(ROOT, "scripts", "sweep.py"), "--deltas", repr(delta), "--xs", repr(xs),
           "--n", str(s["n"]), "--time-scale", repr(s["time_scale"]), "--seeds", f"1-{n}", "--jobs", str(a.jobs),
           "--out", setting_dir(a.work, scene, s), "--bin", a.bin, "-q", "--drop-h5"]
    if s["dt_factor"] != BASE["dt_factor"]:
        cmd.append(f"--produce-arg=--dt-factor={s['dt_factor']:g}")
    if s["protocol"] != "dem":
        cmd.append(f"--produce-arg=--protocol={s['protocol']}")
    if s["loading_fraction"] != 1.0:
        cmd.append(f"--produce-arg=--loading-fraction={s['loading_fraction']:g}")
    print(" ".join(cmd), file=sys.stderr, flush=True)
    return subprocess.run(cmd).returncode


def run(a):
    budget = a.hours * 3600.0 * a.jobs
    for scene, s in sorted(unique_runs(a.work), key=lambda x: cost(*x)):
        missing = seeds_of(scene, s) - len(done_seeds(a.work, scene, s))
        if missing <= 0:
            continue
        need = missing * cost(scene, s)
        if need > budget:
            print(f"stop: the next setting ({scene}, {s}) needs ~{need / 3600:.2f} core-hours, "
                  f"{budget / 3600:.2f} left in this sitting", file=sys.stderr)
            break
        rc = sweep(a, scene, s)
        budget -= need
        if rc == 130:
            return 130
    return 0


def thin_series(src, dst, step):
    """Writes src with every `step`-th unloading frame kept (snapshot spacing step * dphi)."""
    lines = open(src).read().splitlines(True)
    head = [l for l in lines if l.startswith("#")]
    body = [l for l in lines if not l.startswith("#")]
    ip = body[0].rstrip("\n").split("\t").index("phase")
    kept, k = [body[0]], 0
    for l in body[1:]:
        if l.split("\t")[ip] == "unloading":
            k += 1
            if k % step:
                continue
        kept.append(l)
    os.makedirs(os.path.dirname(dst), exist_ok=True)
    with open(dst + ".tmp", "w") as f:
        f.writelines(head + kept)
    os.replace(dst + ".tmp", dst)


def thinned_point(point_dir, step, bindir, info):
    """The whole analysis (transitions, fits, moduli) of the base run's series thinned to
    every `step`-th unloading frame, in point_dir/thin<step>/; returns (row dict, its dir)."""
    d = os.path.join(point_dir, f"thin{step}")
    files = RunFiles(d)
    if not os.path.exists(files.series):
        thin_series(os.path.join(point_dir, "series.tsv"), files.series, step)
    try:
        analyse(files, Tools(bindir), need_trace=False)
    except StageError as e:
        print(f"speed_vs_error.py: {d}: {e}", file=sys.stderr)
    names = [c[0] for c in columns()]
    return dict(zip(names, sweep_row(d, files, info))), d


def pressure_at(point_dir, phi):
    """P of the unloading branch at phi, linear between frames (None outside)."""
    t = read_table(os.path.join(point_dir, "series.tsv"))
    pts = sorted((p, q) for p, q, ph in zip(t["phi"], t["P"], t["phase"]) if ph == "unloading")
    for (x0, y0), (x1, y1) in zip(pts, pts[1:]):
        if x0 <= phi <= x1 and x1 > x0:
            return y0 + (y1 - y0) * (phi - x0) / (x1 - x0)
    return None


def point_row(pd):
    """The sweep.tsv row of one finished point, from its own files (a directory's sweep.tsv may
    list only the points of the sweep that wrote it last)."""
    info = dict(read_json(os.path.join(pd, "point.json")), **read_json(os.path.join(pd, "status.json")))
    return dict(zip([c[0] for c in columns()], sweep_row(pd, RunFiles(pd), info)))


def per_seed(a, scene, knob, value, s):
    """{quantity: [values over seeds]}, cpu seconds per run."""
    delta, xs, _ = SCENES[scene]
    d = setting_dir(a.work, scene, s)
    vals = {q: [] for q in QUANTITIES}
    cpu = []
    for seed in done_seeds(a.work, scene, s):
        pd = os.path.join(d, point_name(delta, xs, seed))
        row = point_row(pd)
        if knob == "dphi" and value != BASE["dphi"]:
            # Every quantity from the thinned frames; the cost stays the base run's.
            thin, pd = thinned_point(pd, int(round(value / BASE["dphi"])), a.bin, row)
            thin["cpu_s"] = row.get("cpu_s")
            row = thin
        for q, (col, _, _) in QUANTITIES.items():
            v = row.get(col) if col else (pressure_at(pd, row["phi_J_1"] + 0.02) if _finite(row.get("phi_J_1")) else None)
            if _finite(v):
                vals[q].append(float(v))
        if _finite(row.get("cpu_s")):
            cpu.append(float(row["cpu_s"]))
    return vals, cpu


def _finite(v):
    try:
        return v is not None and math.isfinite(float(v))
    except (TypeError, ValueError):
        return False


def mean_sem(v):
    if not v:
        return None, None
    m = sum(v) / len(v)
    if len(v) < 2:
        return m, None
    var = sum((x - m) ** 2 for x in v) / (len(v) - 1)
    return m, math.sqrt(var / len(v))


REFERENCES = (("quasistatic", ("protocol", "quasistatic")), ("dem --time-scale 3", ("time_scale", 3.0)),
              ("dem, the paper's settings", ("time_scale", 1.0)))
# Each reference's columns in the long table (the first present one is the primary).
REFERENCE_COLUMNS = {"dem --time-scale 3": ("reference_dem", "error_dem"),
                     "dem, the paper's settings": ("reference_base", "error_base")}
TOLERANCE_QUANTITIES = ("phi_J", "phi_J2", "phi_tilde_J", "Z_tilde_J", "K")


def scene_stats(a, scene):
    """{(knob, value): (values by quantity, cpu seconds, setting)} of one scene."""
    stats = {}
    for _, knob, v, s in (x for x in settings() if x[0] == scene):
        vals, cpu = per_seed(a, scene, knob, v, s)
        stats[(knob, v)] = (vals, cpu, s)
    return stats


def reference_means(stats):
    """{reference name: {quantity: (mean, sem)}} for the references that have run."""
    refs = {}
    for name, key in REFERENCES:
        if key in stats and any(stats[key][0][q] for q in QUANTITIES):
            refs[name] = {q: mean_sem(stats[key][0][q]) for q in QUANTITIES}
    return refs


def table_rows(a):
    """One dict per (scene, knob, value, quantity); the primary reference is the
    quasi-static protocol (the zero-rate limit), the second the slowest DEM setting."""
    rows = []
    for scene in SCENES:
        stats = scene_stats(a, scene)
        refs = reference_means(stats)
        if not refs:
            continue
        primary = next(iter(refs))
        for (knob, v), (vals, cpu, s) in stats.items():
            for q, (_, unit, _) in QUANTITIES.items():
                m, e = mean_sem(vals[q])
                r, re = refs[primary][q]
                row = {"scene": scene, "knob": knob, "value": v, "protocol": s["protocol"],
                       "n_seeds": len(vals[q]), "cpu_s": mean_sem(cpu)[0], "quantity": q, "unit": unit,
                       "mean": m, "sem": e, "reference_from": primary, "reference": r, "reference_sem": re,
                       "error": _diff(m, r)}
                for name, (rc, ec) in REFERENCE_COLUMNS.items():
                    rr = refs.get(name, {}).get(q, (None, None))[0]
                    row[rc], row[ec] = rr, _diff(m, rr)
                rows.append(row)
    return rows


def _diff(m, r):
    return m - r if m is not None and r is not None else None


def _tolerance(q, reference):
    tol = QUANTITIES[q][2]
    if isinstance(tol, str):  # a percentage of the reference
        return abs(reference) * float(tol.rstrip("%")) / 100.0 if reference is not None else None
    return tol


def cheapest_rows(rows):
    """Per scene, reference and setting (cheapest first): each tolerance quantity's error
    and whether all stay within the tolerances (the README's per-scene choice)."""
    out = []
    for scene in SCENES:
        for ref, err_key, ref_key in (("quasistatic", "error", "reference"),) + tuple(
                (name, ec, rc) for name, (rc, ec) in REFERENCE_COLUMNS.items()):
            mine = [r for r in rows if r["scene"] == scene and (ref == r["reference_from"] or err_key != "error")]
            settings_seen = {}
            for r in mine:
                settings_seen.setdefault((r["knob"], r["value"]), {})[r["quantity"]] = r
            base_seen = False
            for (knob, v), by_q in settings_seen.items():
                if knob in BASE and v == BASE[knob]:
                    if base_seen:
                        continue  # the paper's settings, listed once as "base"
                    base_seen, knob, v = True, "base", "paper's"
                cpu = next(iter(by_q.values()))["cpu_s"]
                if cpu is None:
                    continue
                errs, failing, missing = {}, [], []
                for q in TOLERANCE_QUANTITIES:
                    r = by_q.get(q)
                    if q == "phi_J2" and (r is None or r[ref_key] is None):
                        continue  # a scene with one transition
                    if r is None or r[err_key] is None or r["n_seeds"] < 2:
                        missing.append(q)
                        continue
                    errs[q] = r[err_key]
                    if abs(r[err_key]) > _tolerance(q, r[ref_key]):
                        failing.append(q)
                if not errs:
                    continue
                verdict = "within" if not failing and not missing else \
                    ("outside: " + ",".join(failing) if failing else "incomplete: " + ",".join(missing))
                out.append([scene, ref, knob, v, cpu] + [errs.get(q) for q in TOLERANCE_QUANTITIES] + [verdict])
    out.sort(key=lambda r: (list(SCENES).index(r[0]), r[1], r[4]))
    return out


def commit_of_root():
    return subprocess.run(["git", "-C", ROOT, "rev-parse", "--short", "HEAD"], stdout=subprocess.PIPE,
                          text=True).stdout.strip()


LONG_COLUMNS = [
    ("scene", "-", "scene: mono, d<delta>_xs<X_S>"),
    ("knob", "-", "the setting changed from the paper's (time_scale, dt_factor, n, dphi, protocol, loading_fraction; "
                  "combined: dt10_load0.1 = --dt-factor 10 with --loading-fraction 0.1)"),
    ("value", "-", "its value"), ("protocol", "-", "dem or quasistatic"),
    ("n_seeds", "-", "runs averaged"), ("cpu_s", "s", "mean producer CPU seconds per run (NA: not measured)"),
    ("quantity", "-", "phi_J, phi_J2 (second transition), phi_tilde_J, Z_tilde_J (first transition), a (fit of P), "
                      "K (at phi_J + 0.01), P_002 (P at phi_J + 0.02)"),
    ("unit", "-", "unit of mean, sem, reference and error"),
    ("mean", "see unit", "mean over seeds"), ("sem", "see unit", "standard error of the mean over seeds"),
    ("reference_from", "-", "setting that gives the reference: quasistatic (the zero-rate limit) where it has run"),
    ("reference", "see unit", "the reference's mean"),
    ("reference_sem", "see unit", "the reference's standard error over seeds"),
    ("error", "see unit", "mean - reference (systematic)"),
    ("reference_dem", "see unit", "the slowest DEM setting's mean (--time-scale 3; NA until it has run)"),
    ("error_dem", "see unit", "mean - reference_dem"),
    ("reference_base", "see unit", "the paper's settings' mean (N = 2000, --time-scale 1, --dt-factor 50, DEM)"),
    ("error_base", "see unit", "mean - reference_base: what the shortcut changes against the paper's protocol")]


def table(a):
    rows = table_rows(a)
    os.makedirs(os.path.dirname(a.out), exist_ok=True)
    made = f"made by: bench/accuracy/speed_vs_error.py table (commit {commit_of_root()})"
    write_table(a.out, "speed against error of the protocol's settings, one knob at a time from the paper's",
                LONG_COLUMNS, [[r[c[0]] for c in LONG_COLUMNS] for r in rows],
                [made, "base: N = 2000, --time-scale 1, --dt-factor 50, dphi = 1e-3, DEM"])
    cheap = os.path.join(os.path.dirname(a.out), "speed_vs_error_cheapest.tsv")
    cols = [("scene", "-", "scene"), ("reference", "-", "quasistatic (zero-rate limit), dem --time-scale 3 (the "
                                                       "slowest DEM) or the paper's settings"),
            ("knob", "-", "setting changed from the paper's"), ("value", "-", "its value"),
            ("cpu_s", "s", "mean producer CPU seconds per run")] + \
        [(f"error_{q}", "kappa_n / (2 r_L)" if q == "K" else "dimensionless", f"mean - reference of {q}")
         for q in TOLERANCE_QUANTITIES] + \
        [("verdict", "-", "within: every error inside its tolerance; outside: the quantities that are not; "
                          "incomplete: fewer than 2 seeds or a missing value")]
    write_table(cheap, "settings by cost, per scene and reference, against the tolerances", cols,
                cheapest_rows(rows),
                [made, "tolerances: 0.002 in phi_J (each transition), 0.01 in phi_tilde_J, 0.1 in Z_tilde_J, "
                       "5 % of the reference in K; the systematic error is judged, the seed spread is in "
                       "speed_vs_error.tsv"])
    plot(a, rows)
    print(a.out)
    print(cheap)
    return 0


def plot(a, rows):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    qs = list(QUANTITIES)
    for scene in SCENES:
        mine = [r for r in rows if r["scene"] == scene and r["cpu_s"] is not None and r["error"] is not None]
        if not mine:
            continue
        fig, axes = plt.subplots(2, 4, figsize=(16, 7))
        floor = 1e-6  # |error| below this is drawn at it (log axis)
        ref_key = dict(REFERENCES)
        for ax, q in zip(axes.flat, qs):
            # The reference setting itself (error 0 by definition) is not drawn.
            pts = [r for r in mine if r["quantity"] == q and (r["knob"], r["value"]) != ref_key[r["reference_from"]]]
            if not pts:
                ax.axis("off")
                continue
            for knob in KNOBS:
                kp = [r for r in pts if r["knob"] == knob]
                if kp:
                    y = [max(abs(r["error"]), floor) for r in kp]
                    lo = [min(r["sem"] or 0.0, yi - floor) for r, yi in zip(kp, y)]
                    hi = [r["sem"] or 0.0 for r in kp]
                    ax.errorbar([r["cpu_s"] for r in kp], y, yerr=[lo, hi], fmt="o", label=knob, capsize=2)
            front, best = [], float("inf")
            for r in sorted(pts, key=lambda r: r["cpu_s"]):
                if abs(r["error"]) < best:
                    best = abs(r["error"])
                    front.append((r["cpu_s"], max(best, floor)))
            if front:
                ax.step([f[0] for f in front], [f[1] for f in front], where="post", color="k", lw=0.8, label="Pareto")
            tol = _tolerance(q, pts[0]["reference"]) if QUANTITIES[q][2] is not None else None
            if tol:
                ax.axhline(tol, color="grey", ls=":", lw=0.8, label="tolerance")
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.set_title(f"{q} (reference: {pts[0]['reference_from']})", fontsize=9)
            ax.set_xlabel("CPU s per run")
            ax.set_ylabel("|mean - reference|")
        for ax in axes.flat:
            if ax.axison:
                ax.legend(fontsize=7)
                break
        for ax in list(axes.flat)[len(qs):]:
            ax.axis("off")
        fig.suptitle(f"{scene}: systematic error against cost (error bars: seed-to-seed sem)")
        fig.tight_layout()
        fig.savefig(os.path.join(os.path.dirname(a.out), f"speed_vs_error_{scene}.png"), dpi=90)
        plt.close(fig)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("action", choices=["plan", "run", "table"])
    ap.add_argument("--work", default=os.path.join(ROOT, "runs"), help="sweep directories (default ./runs)")
    ap.add_argument("--bin", default=os.path.join(ROOT, "build", "bin"))
    ap.add_argument("--jobs", type=int, default=2, help="points at the same time (one core each)")
    ap.add_argument("--hours", type=float, default=1.0, help="run: wall-clock hours of this sitting")
    ap.add_argument("--out", default=os.path.join(ROOT, "data", "accuracy", "speed_vs_error.tsv"))
    a = ap.parse_args()
    return {"plan": plan, "run": run, "table": table}[a.action](a)


if __name__ == "__main__":
    sys.exit(main())
