#!/usr/bin/python3
"""main_job_spread.py: the seed-to-seed spread of the main job's numbers at its settings, from
the sweep points of the same scene and settings (N = 2000, delta = 0.41, X_S = 0.3, the paper's
rate with --dt-factor 10 --loading-fraction 0.1: the speed-against-error study's setting
"combined"), for scripts/summarize_run.py to print next to each number.

    bench/accuracy/main_job_spread.py [--sweep runs/accuracy/d0.41_xs0.3/n2000_ts1_dt10_dem_load0.1]
                                      [--out data/accuracy/main_job_spread.tsv]

Reads SWEEP/sweep.tsv (scripts/sweep.py), keeps the ok points of that scene, and writes one
row per quantity: mean, standard deviation over seeds, standard error and the number of
seeds.
"""

import argparse
import math
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "scripts"))
from jamlines_py.tables import read_table, write_table  # noqa: E402

SCENE = {"delta": 0.41, "x_s_requested": 0.3, "n": 2000, "time_scale": 1.0}
QUANTITIES = [("phi_J", "phi_J_1", "dimensionless"), ("phi_tilde_J", "phi_tilde_1", "dimensionless"),
              ("Z_tilde_J", "Z_tilde_1", "dimensionless"), ("a", "a", "dimensionless"),
              ("K", "K_1", "kappa_n / (2 r_L)"), ("cpu_s", "cpu_s", "s")]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sweep", default=os.path.join(ROOT, "runs", "accuracy", "d0.41_xs0.3",
                                                    "n2000_ts1_dt10_dem_load0.1"))
    ap.add_argument("--out", default=os.path.join(ROOT, "data", "accuracy", "main_job_spread.tsv"))
    a = ap.parse_args()
    t = read_table(os.path.join(a.sweep, "sweep.tsv"))
    keep = [i for i in range(len(t)) if t["status"][i] == "ok" and all(
        abs(float(t[k][i]) - v) < 1e-9 for k, v in SCENE.items())]
    if len(keep) < 2:
        sys.exit(f"main_job_spread: {len(keep)} finished point(s) of the scene in {a.sweep}: need 2 or more")
    rows = []
    for name, col, unit in QUANTITIES:
        v = [float(t[col][i]) for i in keep if math.isfinite(float(t[col][i]))]
        if not v:
            rows.append([name, unit, None, None, None, 0])
            continue
        m = sum(v) / len(v)
        sd = math.sqrt(sum((x - m) ** 2 for x in v) / (len(v) - 1)) if len(v) > 1 else None
        rows.append([name, unit, m, sd, sd / math.sqrt(len(v)) if sd is not None else None, len(v)])
    commit = subprocess.run(["git", "-C", ROOT, "rev-parse", "--short", "HEAD"], stdout=subprocess.PIPE,
                            text=True).stdout.strip()
    os.makedirs(os.path.dirname(a.out), exist_ok=True)
    write_table(a.out, "the main job's scene at its settings: spread over seeds",
                [("quantity", "-", "phi_J, phi_tilde_J, Z_tilde_J (first transition, jammed side), a (fit of P), "
                                   "K (at phi_J + 0.01), cpu_s (producer CPU seconds, one thread)"),
                 ("unit", "-", "unit of the values"), ("mean", "see unit", "mean over seeds"),
                 ("sd", "see unit", "standard deviation over seeds (what one run may differ by)"),
                 ("sem", "see unit", "standard error of the mean"), ("n_seeds", "-", "seeds")],
                rows, [f"made by: bench/accuracy/main_job_spread.py --sweep {a.sweep} (commit {commit})",
                       "scene: N = 2000, delta = 0.41, X_S = 0.3, --time-scale 1 --dt-factor 10 "
                       "--loading-fraction 0.1 (scripts/main_job.sh)"])
    print(a.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
