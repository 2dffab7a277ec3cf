#!/usr/bin/python3
"""cost_per_point.py: what one point of a sweep costs at the paper's protocol, per delta and N.

Reads the point directories of finished sweeps (point.json, produce.time from GNU time,
status.json), keeps the points run at the paper's rate (--time-scale 1, dt = t_c/50, the
symmetric cycle; a longer --period with a lower --phi0 keeps the rate and is kept), and
writes one row per (delta, N): the producer's CPU seconds per point (median, min, max over
the points), the protocol's steps and the CPU time per particle-step. A (delta, N) without
points of its own gets an estimate, marked as such: its protocol's steps (from
`jamlines-produce --lammps-deck`, which prints them) times N times the CPU time per
particle-step measured at the same delta and the other N, or else at the nearest delta
and the same N.

    bench/cost_per_point.py --bin build/bin RUNS_DIR... [--out bench/results/cost_per_point.tsv]

Never run by the tests; the README quotes the table it writes.
"""
import argparse
import glob
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, os.path.join(ROOT, "scripts"))
from jamlines_py.tables import write_table  # noqa: E402

GRID_DELTAS = [1.0, 0.73, 0.41, 0.22, 0.15]
GRID_N = [2000, 6000]
RATE_KEEPING = ("--phi0=", "--period=")  # options that keep the paper's mean rate (scripts/paper_campaign.sh)
COLUMNS = [  # (name, unit, meaning)
    ("delta", "-", "size ratio r_S / r_L (1: monodisperse)"),
    ("n", "-", "particles N"),
    ("basis", "-", "measured (points of this delta and N) or estimated (how: see the module's docstring)"),
    ("n_points", "-", "points measured"),
    ("xs", "-", "X_S of the measured points (or of the estimate's protocol)"),
    ("steps", "-", "protocol steps of one run (median over the points)"),
    ("cpu_s_median", "s", "producer CPU time (user + system) of one run, median"),
    ("cpu_s_min", "s", "the same, smallest"),
    ("cpu_s_max", "s", "the same, largest"),
    ("cpu_us_per_particle_step", "us", "cpu_s / (steps N), median"),
]


def protocol_steps(bin_dir, n, delta, xs, args, cache):
    """Total steps of the run's protocol, from the LAMMPS deck's header (producer/lammps_deck)."""
    key = (n, delta, xs, tuple(args))
    if key not in cache:
        with tempfile.TemporaryDirectory() as d:
            deck = os.path.join(d, "deck")
            cmd = [os.path.join(bin_dir, "jamlines-produce"), "--n", str(n), "--delta", repr(delta), "--xs", repr(xs),
                   "--lammps-deck", deck] + list(args)
            subprocess.run(cmd, check=True, capture_output=True)
            text = open(os.path.join(deck, "in.jamlines")).read()
        m = re.search(r"# Protocol \(steps[^)]*\):(.*?)\n#[^\n]*?unloading (\d+)", text, re.S)
        if m is None:
            raise SystemExit(f"cost_per_point.py: no step counts in the deck of {cmd}")
        counts = [int(v) for v in re.findall(r"(?:initial|compression|relaxation|loading) (\d+)", m.group(1))]
        cache[key] = sum(counts) + int(m.group(2))
    return cache[key]


def paper_rate(p):
    return p.get("time_scale") == 1.0 and all(a.startswith(RATE_KEEPING) for a in p.get("produce_args", []))


def measured_points(roots, bin_dir, cache):
    out = []
    for root in roots:
        for d in sorted(glob.glob(os.path.join(root, "*", "point.json"))):
            pd = os.path.dirname(d)
            try:
                p = json.load(open(d))
                st = json.load(open(os.path.join(pd, "status.json")))
                wall, user, sys_ = (float(v) for v in open(os.path.join(pd, "produce.time")).read().split()[:3])
            except (OSError, ValueError):
                continue
            if st.get("status") != "ok" or not paper_rate(p):
                continue
            delta = 1.0 if p["x_s_requested"] in (0.0, 1.0) else p["delta"]
            steps = protocol_steps(bin_dir, p["n"], p["delta"], p["x_s_requested"], p.get("produce_args", []), cache)
            out.append({"delta": delta, "n": p["n"], "xs": p["x_s_requested"], "cpu": user + sys_, "steps": steps})
    return out


def row_of(delta, n, pts):
    cpu = [q["cpu"] for q in pts]
    per = [q["cpu"] / (q["steps"] * q["n"]) * 1e6 for q in pts]
    xs = sorted({q["xs"] for q in pts})
    return {"delta": delta, "n": n, "basis": "measured", "n_points": len(pts),
            "xs": ",".join(f"{v:g}" for v in xs), "steps": int(statistics.median(q["steps"] for q in pts)),
            "cpu_s_median": round(statistics.median(cpu), 1), "cpu_s_min": round(min(cpu), 1),
            "cpu_s_max": round(max(cpu), 1), "cpu_us_per_particle_step": round(statistics.median(per), 3)}


def estimate(delta, n, rows, bin_dir, cache):
    """A row without points: steps of the protocol at X_S = 0.1 (0 when monodisperse) times N
    times the per-particle-step cost of the same delta at the other N, else the nearest delta."""
    same_delta = [r for r in rows if r["delta"] == delta and r["basis"] == "measured"]
    same_n = [r for r in rows if r["n"] == n and r["basis"] == "measured"]
    if same_delta:
        src = same_delta[0]
        how = f"estimated: per-particle-step cost of delta {delta:g} at N = {src['n']}"
    elif same_n:
        src = min(same_n, key=lambda r: abs(r["delta"] - delta))
        how = f"estimated: per-particle-step cost of delta {src['delta']:g} at N = {n}"
    else:
        return None
    xs = 0.0 if delta == 1.0 else 0.1
    args = ["--phi0=0.62", "--period=16770"] if 0.2 < delta < 0.25 else []  # scripts/paper_campaign.sh, d0.22
    steps = protocol_steps(bin_dir, n, delta, xs, args, cache)
    cpu = steps * n * src["cpu_us_per_particle_step"] * 1e-6
    return {"delta": delta, "n": n, "basis": how, "n_points": 0, "xs": f"{xs:g}", "steps": steps,
            "cpu_s_median": round(cpu, 1), "cpu_s_min": "NA", "cpu_s_max": "NA",
            "cpu_us_per_particle_step": src["cpu_us_per_particle_step"]}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("roots", nargs="+", help="sweep directories (their point directories are read)")
    ap.add_argument("--bin", default=os.path.join(ROOT, "build", "bin"))
    ap.add_argument("--out", default=os.path.join(ROOT, "bench", "results", "cost_per_point.tsv"))
    a = ap.parse_args()
    cache = {}
    pts = measured_points(a.roots, a.bin, cache)
    rows = []
    for delta in GRID_DELTAS:
        for n in GRID_N:
            mine = [q for q in pts if q["delta"] == delta and q["n"] == n]
            if mine:
                rows.append(row_of(delta, n, mine))
    for delta in GRID_DELTAS:
        for n in GRID_N:
            if not any(r["delta"] == delta and r["n"] == n for r in rows):
                r = estimate(delta, n, rows, a.bin, cache)
                if r:
                    rows.append(r)
    rows.sort(key=lambda r: (-r["delta"], r["n"]))
    commit = subprocess.run(["git", "-C", ROOT, "rev-parse", "--short", "HEAD"], stdout=subprocess.PIPE,
                            text=True).stdout.strip()
    notes = [f"made by: bench/cost_per_point.py {' '.join(sys.argv[1:])} (commit {commit})",
             "one point of a sweep at the paper's protocol (--time-scale 1, dt = t_c/50), the producer on one thread "
             "(the analysis of a point takes seconds)",
             "measured: GNU time of the producer in sweeps that ran two points at once on two cores"]
    names = [c[0] for c in COLUMNS]
    write_table(a.out, "jamlines: the cost of one point, per delta and N", COLUMNS,
                [[r[k] for k in names] for r in rows], notes=notes)
    print(f"cost_per_point.py: {len(pts)} points, {len(rows)} rows -> {a.out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
