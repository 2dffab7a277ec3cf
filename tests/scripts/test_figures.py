#!/usr/bin/python3
"""test_figures: scripts/sweep.py and scripts/figures.py end to end on a micro sweep (one point,
N = 200, time scale 0.01): the point's files and sweep.tsv, resuming without rework, a failing
point reported with its error, then every figure's PNG and TSV (columns, finite numbers).

Usage: test_figures.py BIN_DIR   (the directory holding jamlines and jamlines-produce)
Exit status 77 (ctest SKIP_RETURN_CODE) when numpy, h5py or matplotlib is missing."""

import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time

SKIP = 77
HERE = os.path.dirname(os.path.abspath(__file__))
SCRIPTS = os.path.join(os.path.dirname(os.path.dirname(HERE)), "scripts")

try:
    import h5py  # noqa: F401  (the trace stage)
    import matplotlib  # noqa: F401
    import numpy  # noqa: F401
except ImportError as e:
    print(f"test_figures: skipped: {e} (Debian's python3-numpy, python3-h5py, python3-matplotlib)")
    sys.exit(SKIP)

sys.path.insert(0, SCRIPTS)
from jamlines_py.tables import read_table  # noqa: E402

FAILURES = []


def check(cond, what):
    if not cond:
        FAILURES.append(what)
        print(f"FAIL: {what}", flush=True)
    return cond


def run(args, **kw):
    t0 = time.monotonic()
    p = subprocess.run([sys.executable] + args, capture_output=True, text=True, **kw)
    print(f"$ {' '.join(os.path.basename(a) if i == 0 else a for i, a in enumerate(args))}  "
          f"-> {p.returncode} ({time.monotonic() - t0:.1f} s)", flush=True)
    return p


def finite_column(t, name, rows=None):
    v = t[name]
    if isinstance(v, list):
        return False
    sel = v if rows is None else v[rows]
    return sel.size > 0 and all(math.isfinite(x) for x in sel)


# Each figure: columns its table must have, and those that must be finite on every row
# (restricted to rows whose `kind` column equals the given value, when one is given).
EXPECTED = {
    "fig01_particle_numbers": (["delta", "x_s_requested", "x_s", "N_L", "N_S"], ["delta", "N_L", "N_S"], None),
    "fig02_protocol": (["run", "kind", "time", "phi", "E_kin", "E_pot", "E_ratio"], ["time", "phi", "E_kin"], "trace"),
    "fig03_fraction_jammed": (["run", "delta", "x_s", "phi", "n_L", "n_S"], ["phi", "n_L", "n_S", "delta"], None),
    "fig04_dn_dphi": (["run", "phi", "dn_L_dphi", "dn_S_dphi"], ["phi", "dn_L_dphi", "dn_S_dphi"], None),
    "fig05_jamming_density": (["kind", "delta", "x_s", "n_points", "phi_J_1", "phi_J_1_sd", "phi_J_2", "phi_furnas"],
                              ["delta", "x_s", "phi_J_1"], "sweep"),
    "fig06_mean_overlaps": (["kind", "delta", "x_s", "alpha_LL_1", "alpha_LS_1", "alpha_SS_1", "alpha_SS_2"],
                            ["alpha_LL_1", "alpha_LS_1", "alpha_SS_1"], "sweep"),
    "fig07_jamming_density_nonrattlers": (["kind", "x_s", "phi_tilde_1", "phi_tilde_2", "phi_furnas"],
                                          ["phi_tilde_1"], "sweep"),
    "fig08_partial_jamming_density": (["kind", "x_s", "phi_tilde_L_1", "phi_tilde_S_1"],
                                      ["phi_tilde_L_1", "phi_tilde_S_1"], "sweep"),
    "fig09_partial_contact_numbers": (["kind", "x_s", "Z_tilde_LL_1", "Z_tilde_LS_1", "Z_tilde_SS_1", "Z_tilde_SL_1",
                                       "Z_tilde_1"], ["Z_tilde_LL_1", "Z_tilde_SL_1", "Z_tilde_1"], "sweep"),
    "fig10_species_pressure": (["run", "phi", "P_L", "P_S"], ["phi", "P_L", "P_S"], None),
    "fig11_species_modulus": (["run", "part", "phi", "K_fit", "K_five_point", "fit_of"], ["phi"], None),
    "fig12_bulk_modulus_xs": (["kind", "x_s", "K_L_1", "K_S_1", "K_1", "K_2", "K_err_1"], ["K_1", "K_L_1", "K_S_1"],
                              "sweep"),
    "fig13_restitution": (["delta", "e_LL", "e_LS", "e_SS"], ["delta", "e_LL"], None),
    "fig14_contact_type_pressure_modulus": (["run", "part", "phi", "value", "K_five_point", "fit_of"], ["phi"], None),
    "fig15_fit_parameters_delta_large": (["run", "quantity", "kind", "phi", "P", "n", "phi_max", "phi_J", "a", "P0",
                                          "chosen"], ["n", "phi_max"], "scan"),
    "fig17_pressure_vs_overlap": (["run", "type", "alpha", "P", "slope"], ["alpha", "P", "slope"], None),
}


def check_figure(out, stem, cols, finite, kind):
    png, tsv = os.path.join(out, stem + ".png"), os.path.join(out, stem + ".tsv")
    if not check(os.path.exists(png) and os.path.exists(tsv), f"{stem}: PNG and TSV written"):
        return
    with open(png, "rb") as f:
        check(f.read(8) == b"\x89PNG\r\n\x1a\n" and os.path.getsize(png) > 5000, f"{stem}.png is a PNG")
    t = read_table(tsv)
    check(any("columns" in c for c in t.comments) and t.comments and t.comments[0].startswith(stem),
          f"{stem}.tsv: comment header with title and column units")
    for c in cols:
        check(t.has(c), f"{stem}.tsv: column {c}")
    check(len(t) > 0, f"{stem}.tsv: has rows")
    rows = None
    if kind is not None and t.has("kind"):
        rows = numpy.array([i for i, k in enumerate(t["kind"]) if k == kind], dtype=int)
        check(rows.size > 0, f"{stem}.tsv: rows of kind {kind}")
    for c in finite:
        if t.has(c):
            check(finite_column(t, c, rows), f"{stem}.tsv: column {c} finite")
    # Figures with a `run` column hold data of the run given.
    if t.has("run"):
        check(len(set(t["run"])) >= 1, f"{stem}.tsv: run names")


def main():
    if len(sys.argv) != 2:
        print("usage: test_figures.py BIN_DIR", file=sys.stderr)
        return 2
    bin_dir = sys.argv[1]
    for exe in ("jamlines", "jamlines-produce"):
        if not os.access(os.path.join(bin_dir, exe), os.X_OK):
            print(f"test_figures: {os.path.join(bin_dir, exe)} is not built", file=sys.stderr)
            return 1
    tmp = tempfile.mkdtemp(prefix="jamlines-test-figures-")
    try:
        sweep = os.path.join(tmp, "sweep")
        args = [os.path.join(SCRIPTS, "sweep.py"), "--deltas", "0.41", "--xs", "0.3", "--n", "200", "--time-scale",
                "0.01", "--seeds", "1", "--out", sweep, "--bin", bin_dir]
        p = run(args)
        check(p.returncode == 0, f"sweep.py exits 0 (stderr: {p.stderr.strip()[-400:]})")
        point = os.path.join(sweep, "delta0.41_xs0.3_seed1")
        for f in ("point.json", "run.h5", "trace.tsv", "series.tsv", "transitions.json", "fit_P.json", "fit_P_L.json",
                  "fit_P_S.json", "fit_P_LL.json", "fit_P_SS.json", "fit_P_LS.json", "modulus.json", "status.json"):
            check(os.path.exists(os.path.join(point, f)), f"point file {f}")
        t = read_table(os.path.join(sweep, "sweep.tsv"))
        check(len(t) == 1, "sweep.tsv has one row")
        check(t["status"] == ["ok"], "the point's status is ok")
        check(t["N_L"][0] + t["N_S"][0] == 200, "N_L + N_S = N")
        check(abs(t["x_s"][0] - 0.3) < 0.02, f"realised X_S near 0.3 ({t['x_s'][0]})")
        for c in ("phi_J_1", "phi_tilde_1", "phi_tilde_L_1", "phi_tilde_S_1", "Z_tilde_LL_1", "alpha_LL_1",
                  "K_1", "K_err_1", "K_L_1", "K_S_1"):
            check(finite_column(t, c), f"sweep.tsv: {c} finite")
        # The fit of P: its values, or none when it fails its transition check (which fit_P.json then says).
        with open(os.path.join(point, "fit_P.json")) as f:
            fit_check = (json.load(f).get("chosen") or {}).get("transition_check")
        if t["fit_status"][0] == "outside-transition":
            check(fit_check not in (None, "ok"), f"an outside-transition fit fails its check ({fit_check})")
            check(t["a"][0] is None or not math.isfinite(t["a"][0]), "no exponent from an outside-transition fit")
        else:
            check(finite_column(t, "a") and finite_column(t, "P0"), "sweep.tsv: a and P0 finite")
        check(0.6 < t["phi_J_1"][0] < 0.82, f"phi_J_1 inside the cycle ({t['phi_J_1'][0]})")
        k_sum = t["K_L_1"][0] + t["K_S_1"][0]
        check(abs(t["K_1"][0] - k_sum) <= 1e-9 * abs(k_sum), f"K_1 = K_L_1 + K_S_1 ({t['K_1'][0]} vs {k_sum})")
        check(t["fit_status"][0] in ("converged", "no-choice", "did-not-converge", "outside-transition"),
              "fit status recorded")

        # Resuming: nothing is redone, outputs keep their modification times.
        stamps = {f: os.path.getmtime(os.path.join(point, f)) for f in ("run.h5", "series.tsv", "modulus.json")}
        p = run(args)
        check(p.returncode == 0 and "already done" in p.stderr, "a second sweep.py run skips the finished point")
        check(all(os.path.getmtime(os.path.join(point, f)) == m for f, m in stamps.items()),
              "resuming leaves the outputs untouched")

        # Same directory, other parameters: refused for that point, not silently reused.
        p = run(args[:-4] + ["--n", "300", "--out", sweep, "--bin", bin_dir])
        check(p.returncode == 1 and "use another --out" in p.stderr, "a point made with other parameters is refused")
        st = read_table(os.path.join(sweep, "sweep.tsv"))
        check(st["status"] == ["failed"] and "n = 200" in st["error"][0], "the refused point is failed in sweep.tsv")
        p = run([os.path.join(SCRIPTS, "sweep.py"), "--collect-only", "--out", sweep])
        check(p.returncode == 0 and read_table(os.path.join(sweep, "sweep.tsv"))["status"] == ["ok"],
              "--collect-only rebuilds sweep.tsv from the untouched point")

        # A failing point is reported with its error; the sweep's exit status says so.
        bad = os.path.join(tmp, "bad")
        p = run([os.path.join(SCRIPTS, "sweep.py"), "--deltas", "0.41", "--xs", "0.3", "--n", "200", "--time-scale",
                 "0.01", "--out", bad, "--bin", bin_dir, "--produce-arg=--dt-factor=1"])
        check(p.returncode == 1, "a failed point gives exit status 1")
        tb = read_table(os.path.join(bad, "sweep.tsv"))
        check(tb["status"] == ["failed"] and "dt-factor" in tb["error"][0],
              f"the failed point's error names the flag ({tb['error'][0] if len(tb) else 'no row'})")
        p = run([os.path.join(SCRIPTS, "sweep.py"), "--deltas", "1.5", "--xs", "0.3", "--out", bad])
        check(p.returncode == 2 and "--deltas" in p.stderr, "an out-of-range --deltas is a usage error")

        # Figures: the sweep plus a bare run.h5 (derived files made in the cache, not beside it).
        out = os.path.join(tmp, "figures")
        p = run([os.path.join(SCRIPTS, "figures.py"), "--sweep", sweep, "--run", os.path.join(point, "run.h5"),
                 "--out", out, "--bin", bin_dir, "--dpi", "60"])
        check(p.returncode == 0, f"figures.py exits 0 (stderr: {p.stderr.strip()[-600:]})")
        for stem, (cols, finite, kind) in EXPECTED.items():
            check_figure(out, stem, cols, finite, kind)
        with open(os.path.join(out, "figures.txt")) as f:
            summary = f.read()
        check("fig16\tskipped" in summary, "Fig. 16 (delta < 0.3) is skipped with a note")
        check(not os.path.exists(os.path.join(point, "derived")), "figures.py writes nothing into its inputs")
        check(os.path.isdir(os.path.join(out, "derived")), "derived files of the bare run.h5 are in OUT/derived")

        # Without a sweep, the sweep figures are skipped with a note, not failed.
        out2 = os.path.join(tmp, "figures-nosweep")
        p = run([os.path.join(SCRIPTS, "figures.py"), "--run", point, "--out", out2, "--bin", bin_dir,
                 "--only", "1,5,12,13"])
        check(p.returncode == 0, "figures.py without --sweep exits 0")
        with open(os.path.join(out2, "figures.txt")) as f:
            summary = f.read()
        check("fig05\tskipped\tneeds --sweep" in summary and "fig12\tskipped\tneeds --sweep" in summary,
              "sweep figures skipped with a note")
        check(os.path.exists(os.path.join(out2, "fig13_restitution.png")), "closed-form figures still made")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    if FAILURES:
        print(f"test_figures: {len(FAILURES)} checks failed")
        return 1
    print("test_figures: all checks passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
