#!/usr/bin/python3
"""quasistatic_acceptance.py: the quasi-static protocol against its acceptance targets, and
its cost next to the DEM protocol's on the same scenes. Never run by the tests.

    bench/accuracy/quasistatic_acceptance.py [--work DIR] [--bin DIR] [--seeds 1,2,3]

Scenes: monodisperse N = 1000 (seeds as given, --refine-phi-j 1e-5), both protocols, and
delta = 0.15, X_S = 0.1, N = 2000 (the first seed), quasi-static only: its DEM cost at the
paper's protocol is that of the campaign's runs (speed_vs_error.py's table). Per run it writes
DIR/<scene>_<protocol>_seed<s>/ (run.h5 removed once series.tsv exists); a run whose
series exists is not made again, so the script resumes. Then it writes
bench/results/quasistatic_acceptance.tsv, one row per run:
  phi_J (first transition on the unloading grid), Z~ there (jammed side, extrapolated),
  the second transition's phi_J (NA when none), the lowest jammed unloading state (the
  bisection's with --refine-phi-j) and its Z~, the exponent a of P = P0 (phi - phi_J)^a
  fitted with phi_J fixed at that state and phi up to phi_J + 0.01, and the producer's
  CPU seconds.
"""

import argparse
import json
import os
import resource
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, os.path.join(ROOT, "scripts"))
from jamlines_py.tables import write_table  # noqa: E402

SCENES = {
    "mono_n1000": ["--n", "1000", "--delta", "1", "--xs", "0"],
    "d0.15_xs0.1_n2000": ["--n", "2000", "--delta", "0.15", "--xs", "0.1"],
}
PROTOCOLS = {
    "quasistatic": ["--protocol", "quasistatic", "--refine-phi-j", "1e-5"],
    "dem": ["--protocol", "dem", "--time-scale", "1"],
}
COLUMNS = [
    ("scene", "scene name (N, delta, X_S)", "-"),
    ("protocol", "quasistatic (FIRE 2.0, --refine-phi-j 1e-5) or dem (--time-scale 1, the paper's)", "-"),
    ("seed", "producer seed", "-"),
    ("cpu_s", "producer CPU time (user + system)", "s"),
    ("work", "minimiser iterations (quasistatic) or particle-steps (dem)", "-"),
    ("phi_J", "first transition: peak of dn_L/dphi on the unloading branch", "dimensionless"),
    ("Z_tilde_J", "Z~ at phi_J from the jammed side (jamlines transitions)", "dimensionless"),
    ("phi_J2", "second transition (NA: none found)", "dimensionless"),
    ("phi_last_jammed", "lowest-phi unloading frame with n_L > 0.5", "dimensionless"),
    ("Z_tilde_last_jammed", "Z~ of that frame", "dimensionless"),
    ("a_near", "a of P = P0 (phi - phi_last_jammed)^a, phi_J fixed, phi <= phi_last_jammed + 0.01, relative "
               "residuals (quasistatic only)",
     "dimensionless"),
    ("a_near_err", "its standard error (covariance)", "dimensionless"),
]


def run(cmd, log):
    with open(log, "a") as f:
        f.write(" ".join(cmd) + "\n")
        return subprocess.run(cmd, stdout=subprocess.PIPE, stderr=f, text=True, check=True).stdout


def produce(bindir, d, args):
    """Runs the producer once; returns (cpu seconds, work) from the children's rusage."""
    done = os.path.join(d, "produce.json")
    if os.path.exists(done):
        with open(done) as f:
            return json.load(f)
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    run([os.path.join(bindir, "jamlines-produce")] + args + ["-o", os.path.join(d, "run.h5"), "--force"],
        os.path.join(d, "log.txt"))
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
    info = json.loads(run([os.path.join(bindir, "jamlines"), "info", os.path.join(d, "run.h5"), "--json"],
                          os.path.join(d, "log.txt")))
    par = info.get("parameters", {})
    work = par.get("total_steps", 0) * par.get("n", 0) if "total_steps" in par else None
    out = {"cpu_s": cpu, "work": work, "when": time.strftime("%Y-%m-%d")}
    with open(done, "w") as f:
        json.dump(out, f)
    return out


def read_series(path):
    rows = [l.rstrip("\n").split("\t") for l in open(path) if not l.startswith("#")]
    head = rows[0]
    return [dict(zip(head, r)) for r in rows[1:]]


def num(x):
    try:
        return float(x)
    except (TypeError, ValueError):
        return float("nan")


def analyse(bindir, d, produced, quasistatic):
    series = os.path.join(d, "series.tsv")
    log = os.path.join(d, "log.txt")
    jl = os.path.join(bindir, "jamlines")
    if not os.path.exists(series):
        run([jl, "series", os.path.join(d, "run.h5"), "-o", series], log)
    if os.path.exists(os.path.join(d, "run.h5")):
        if produced.get("work") is None:  # a quasi-static file: its iterations are the last frame's step
            rows = read_series(series)
            produced["work"] = int(num(rows[-1]["step"]))
            with open(os.path.join(d, "produce.json"), "w") as f:
                json.dump(produced, f)
        os.remove(os.path.join(d, "run.h5"))
    tr = json.loads(run([jl, "transitions", series, "--json"], log))
    first, second = tr.get("first") or {}, tr.get("second") or {}
    down = [r for r in read_series(series) if r["phase"] == "unloading"]
    jammed = [r for r in down if num(r["n_L"]) > 0.5]
    last = min(jammed, key=lambda r: num(r["phi"])) if jammed else None
    a = a_err = float("nan")
    if last is not None and quasistatic:  # a DEM branch's lowest jammed frame is not its unjamming point
        pj = num(last["phi"])
        try:
            # Relative residuals: the points span four decades of phi - phi_J (the bisection's
            # states), and absolute ones would let the last few decide a.
            fit = json.loads(run([jl, "fit", series, "--phi-j", repr(pj - 1e-12), "--phi-max", repr(pj + 0.01),
                                  "--relative", "--json"], log))
            f = (fit.get("chosen") or {}).get("fit") or {}
            a, a_err = f.get("a", float("nan")), (f.get("errors") or {}).get("a", float("nan"))
        except subprocess.CalledProcessError:
            pass
    zt = (first.get("at_transition") or {}).get("Z_tilde", {}).get("value")
    return {
        "phi_J": first.get("phi_J"),
        "Z_tilde_J": zt,
        "phi_J2": second.get("phi_J") if second else None,
        "phi_last_jammed": num(last["phi"]) if last else None,
        "Z_tilde_last_jammed": num(last["Z_tilde"]) if last else None,
        "a_near": a,
        "a_near_err": a_err,
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--work", default=os.path.join(ROOT, "runs", "quasistatic_acceptance"))
    ap.add_argument("--bin", default=os.path.join(ROOT, "build", "bin"))
    ap.add_argument("--seeds", default="1,2,3")
    ap.add_argument("--out", default=os.path.join(ROOT, "bench", "results", "quasistatic_acceptance.tsv"))
    a = ap.parse_args()
    seeds = [int(s) for s in a.seeds.split(",")]
    rows = []
    for scene, sargs in SCENES.items():
        for proto, pargs in PROTOCOLS.items():
            if proto == "dem" and not scene.startswith("mono"):
                continue
            for seed in seeds if scene.startswith("mono") else seeds[:1]:
                d = os.path.join(a.work, f"{scene}_{proto}_seed{seed}")
                os.makedirs(d, exist_ok=True)
                print(f"{scene} {proto} seed {seed}", file=sys.stderr, flush=True)
                produced = produce(a.bin, d, sargs + pargs + ["--seed", str(seed), "--quiet"])
                res = analyse(a.bin, d, produced, proto == "quasistatic")
                rows.append({"scene": scene, "protocol": proto, "seed": seed, "cpu_s": produced["cpu_s"],
                             "work": produced["work"], **res})
    commit = subprocess.run(["git", "-C", ROOT, "rev-parse", "--short", "HEAD"], stdout=subprocess.PIPE,
                            text=True).stdout.strip()
    notes = [f"made by: bench/accuracy/quasistatic_acceptance.py --seeds {a.seeds} (commit {commit})",
             "acceptance (monodisperse, quasistatic): phi_J in [0.632, 0.655]; |Z_tilde_J - 6| <= 0.25; "
             "|Z_tilde_last_jammed - 6| <= 0.05; |a_near - 1| <= 0.05"]
    columns = [(name, unit, meaning) for name, meaning, unit in COLUMNS]
    table = [[r[name] for name, _, _ in COLUMNS] for r in rows]
    write_table(a.out, "the quasi-static protocol's acceptance and cost, with the DEM protocol's", columns, table, notes)
    print(a.out)


if __name__ == "__main__":
    sys.exit(main())
