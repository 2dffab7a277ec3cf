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
from jamlines_py.tools import Tools  # noqa: E402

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
}
# The costliest settings are run on the two-transition scene only, to keep the grid near
# ten core-hours: delta = 0.15 at X_S = 0.3 gets the cheap side of each knob.
SKIP = {("d0.15_xs0.3", "time_scale", 3.0), ("d0.15_xs0.3", "n", 6000), ("d0.15_xs0.3", "dt_factor", 100.0),
        ("d0.15_xs0.1", "dt_factor", 100.0)}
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
# Core-seconds of one N = 2000 run at the base settings, by delta (measured on this
# machine's kind, one thread; the model scales it by N, time-scale and dt-factor).
BASE_COST = {1.0: 40.0, 0.41: 70.0, 0.15: 900.0}
QS_COST = {1.0: 100.0, 0.41: 200.0, 0.15: 350.0}  # bench/results/quasistatic_acceptance.tsv (0.41: a guess)


def setting_of(knob, value):
    s = dict(BASE)
    s[knob] = value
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


def series_rows(path):
    t = read_table(path)
    return t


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


def per_seed(a, scene, knob, value, s):
    """{quantity: [values over seeds]}, cpu seconds per run."""
    delta, xs, _ = SCENES[scene]
    d = setting_dir(a.work, scene, s)
    vals = {q: [] for q in QUANTITIES}
    cpu = []
    sweep_tsv = os.path.join(d, "sweep.tsv")
    if not os.path.exists(sweep_tsv):
        return vals, cpu
    t = read_table(sweep_tsv)
    for i, point in enumerate(t["point"]):
        seed = int(t["seed"][i])
        if point != point_name(delta, xs, seed) or t["status"][i] != "ok" or seed > seeds_of(scene, s):
            continue
        pd = os.path.join(d, point)
        row = {c: t[c][i] for c in t.names}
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


def table(a):
    rows = []
    for scene in SCENES:
        stats = {}
        for _, knob, v, s in (x for x in settings() if x[0] == scene):
            vals, cpu = per_seed(a, scene, knob, v, s)
            stats[(knob, v)] = (vals, cpu, s)
        ref_key = ("protocol", "quasistatic")
        ref_name = "quasistatic"
        if ref_key not in stats or not any(stats[ref_key][0][q] for q in QUANTITIES):
            ref_key, ref_name = ("time_scale", 3.0), "dem --time-scale 3"
        if ref_key not in stats:
            continue
        for (knob, v), (vals, cpu, s) in stats.items():
            for q, (_, unit, _) in QUANTITIES.items():
                m, e = mean_sem(vals[q])
                r, _ = mean_sem(stats[ref_key][0][q])
                rows.append([scene, knob, v, s["protocol"], len(vals[q]), mean_sem(cpu)[0], q, unit, m, e,
                             ref_name, r, (m - r) if m is not None and r is not None else None])
    cols = [("scene", "-", "scene: mono, d<delta>_xs<X_S>"),
            ("knob", "-", "the setting changed from the paper's (time_scale, dt_factor, n, dphi, protocol)"),
            ("value", "-", "its value"), ("protocol", "-", "dem or quasistatic"),
            ("n_seeds", "-", "runs averaged"), ("cpu_s", "s", "mean producer CPU seconds per run (NA: not measured)"),
            ("quantity", "-", "phi_J, phi_J2, phi_tilde_J, Z_tilde_J (first transition), a (fit of P), "
                              "K (at phi_J + 0.01), P_002 (P at phi_J + 0.02)"),
            ("unit", "-", "unit of mean, sem, reference and error"),
            ("mean", "see unit", "mean over seeds"), ("sem", "see unit", "standard error of the mean over seeds"),
            ("reference_from", "-", "setting that gives the reference"),
            ("reference", "see unit", "the reference's mean"), ("error", "see unit", "mean - reference (systematic)")]
    os.makedirs(os.path.dirname(a.out), exist_ok=True)
    commit = subprocess.run(["git", "-C", ROOT, "rev-parse", "--short", "HEAD"], stdout=subprocess.PIPE,
                            text=True).stdout.strip()
    write_table(a.out, "speed against error of the protocol's settings, one knob at a time from the paper's", cols, rows,
                [f"made by: bench/accuracy/speed_vs_error.py table (commit {commit})",
                 "base: N = 2000, --time-scale 1, --dt-factor 50, dphi = 1e-3, DEM; tolerances for the "
                 "cheapest-setting summary: 0.002 in phi_J, 0.01 in phi_tilde_J, 0.1 in Z_tilde_J, 5 % in K"])
    plot(a, rows)
    print(a.out)
    return 0


def _setting_name(r):
    """The reference_from text of the setting of table row r."""
    if r[1] == "protocol" and r[2] == "quasistatic":
        return "quasistatic"
    if r[1] == "time_scale" and r[2] == 3.0:
        return "dem --time-scale 3"
    return None


def plot(a, rows):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    qs = list(QUANTITIES)
    for scene in SCENES:
        mine = [r for r in rows if r[0] == scene and r[5] is not None and r[12] is not None]
        if not mine:
            continue
        fig, axes = plt.subplots(2, 4, figsize=(16, 7))
        floor = 1e-6  # |error| below this is drawn at it (log axis)
        for ax, q in zip(axes.flat, qs):
            # The reference setting itself (error 0 by definition) is not drawn.
            pts = [r for r in mine if r[6] == q and r[10] != _setting_name(r)]
            if not pts:
                ax.axis("off")
                continue
            for knob in KNOBS:
                kp = [r for r in pts if r[1] == knob]
                if kp:
                    y = [max(abs(r[12]), floor) for r in kp]
                    lo = [min(r[9] or 0.0, yi - floor) for r, yi in zip(kp, y)]
                    hi = [r[9] or 0.0 for r in kp]
                    ax.errorbar([r[5] for r in kp], y, yerr=[lo, hi], fmt="o", label=knob, capsize=2)
            front, best = [], float("inf")
            for r in sorted(pts, key=lambda r: r[5]):
                if abs(r[12]) < best:
                    best = abs(r[12])
                    front.append((r[5], max(best, floor)))
            if front:
                ax.step([f[0] for f in front], [f[1] for f in front], where="post", color="k", lw=0.8, label="Pareto")
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.set_title(f"{q} (reference: {pts[0][10]})", fontsize=9)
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
