#!/usr/bin/python3
"""transition_check.py: the second-transition criterion of `jamlines transitions` checked on kept
series against the number of transitions the paper's diagram has at each point.

Reads every SERIES/delta<d>_xs<x>_seed<s>.tsv (kept series) or SERIES/delta<d>_xs<x>_seed<s>/series.tsv
(a sweep's point directories), runs `jamlines transitions FILE --json` on it and
writes one row per series: expected and found transitions, and the criterion's key quantities on
the n_S peak it judged (significance, separation, n_S/n_L just above the first transition, the
rate of rise of n_S just above the first transition against that at the peak, the share of
the later rise of n_S the peak carries). Exit status 1 when a series disagrees with the
expectation or has none.

Usage: scripts/transition_check.py [--series DIR] [--expected FILE] [--out FILE] [--bin DIR]
"""

import argparse
import os
import re
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from jamlines_py.tables import TableError, read_table, write_table  # noqa: E402
from jamlines_py.tools import ToolError, Tools, default_bin_dir  # noqa: E402

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
NAME = re.compile(r"^delta([0-9.]+)_xs([0-9.]+)_seed([0-9]+)(\.tsv)?$")

COLUMNS = [
    ("point", "-", "delta<d>_xs<x>"),
    ("delta", "dimensionless", "size ratio r_S / r_L"),
    ("xs", "dimensionless", "requested X_S"),
    ("seed", "-", "seed of the run"),
    ("expected", "-", "transitions in the paper's diagram (transition_expected.tsv)"),
    ("found", "-", "transitions found by jamlines transitions"),
    ("agree", "-", "1 when found = expected"),
    ("phi_J1", "dimensionless", "first transition (n_L peak)"),
    ("phi_J2", "dimensionless", "second transition (NA: none)"),
    ("phi_S", "dimensionless", "the n_S peak the criterion judged: the accepted one, else the closest miss"),
    ("significance", "sigma", "the rise of n_S the peak carries over its noise (test 1)"),
    ("separation", "half-widths", "its distance from the n_L peak over the two facing half-widths (test 2)"),
    ("n_S_first", "dimensionless", "median n_S just above the first transition"),
    ("n_L_first", "dimensionless", "median n_L there"),
    ("small_ratio", "dimensionless", "n_S_first / n_L_first (test 3)"),
    ("rise_after_first", "dimensionless", "rise of n_S from n_S_first to the top of the branch"),
    ("rate_ratio", "dimensionless", "rate of rise of n_S just above the first transition over that at the peak (test 4)"),
    ("rise_share", "dimensionless", "share of it from half-way to as far beyond the peak (test 5)"),
    ("failed", "-", "the tests the peak failed (none: accepted)"),
]


def git_commit():
    try:
        sha = subprocess.run(["git", "-C", REPO, "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                             check=True).stdout.strip()
        dirty = subprocess.run(["git", "-C", REPO, "status", "--porcelain", "--untracked-files=no"],
                               capture_output=True, text=True, check=True).stdout.strip()
        return sha + (" (with uncommitted changes)" if dirty else "")
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def series_path(root, name):
    """A kept series file, or the series.tsv of a sweep's point directory."""
    return os.path.join(root, name) if name.endswith(".tsv") else os.path.join(root, name, "series.tsv")


def read_expected(path):
    t = read_table(path)
    return {(round(float(d), 4), round(float(x), 4)): int(n)
            for d, x, n in zip(t["delta"], t["xs"], t["transitions"])}


def failed_tests(passed):
    names = [k for k in ("significant", "resolved", "small_rattlers_at_first", "joins_late", "carries_rise")
             if not passed.get(k)]
    return ",".join(names) if names else "none"


def check_one(tools, path, delta, xs, seed, expected):
    _, tr = tools.json([tools.jamlines, "transitions", path, "--json"])
    second = tr.get("second")
    found = 2 if second else 1
    crit = tr.get("second_criterion") or {}
    cand = crit.get("candidate") or {}
    peak = cand.get("peak") or {}
    exp = expected.get((round(delta, 4), round(xs, 4)))
    return [f"delta{delta:g}_xs{xs:g}", delta, xs, seed, exp, found, None if exp is None else int(found == exp),
            tr["first"]["phi_J"], second["phi_J"] if second else None, peak.get("phi"), cand.get("rise_significance"),
            cand.get("separation_ratio"), cand.get("n_S_at_first"), cand.get("n_L_at_first"),
            cand.get("small_ratio_at_first"), cand.get("rise_after_first"), cand.get("rate_ratio"),
            cand.get("rise_share"),
            failed_tests(cand.get("passed", {})) if cand else "no n_S peak"]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--series", default=os.path.join(REPO, "data", "paper", "series"))
    ap.add_argument("--expected", default=os.path.join(REPO, "data", "paper", "transition_expected.tsv"))
    ap.add_argument("--out", default=os.path.join(REPO, "data", "paper", "transition_check.tsv"))
    ap.add_argument("--bin", default=default_bin_dir())
    a = ap.parse_args()
    tools = Tools(a.bin)
    why = tools.check(need_producer=False)
    if why:
        sys.exit(f"transition_check: {why}")
    try:
        expected = read_expected(a.expected)
        files = sorted(f for f in os.listdir(a.series) if NAME.match(f) and os.path.isfile(series_path(a.series, f)))
    except (TableError, OSError) as e:
        sys.exit(f"transition_check: {e}")
    if not files:
        sys.exit(f"transition_check: {a.series}: no delta<d>_xs<x>_seed<s>.tsv")
    key = lambda f: tuple(float(g) for g in NAME.match(f).groups()[:3])  # noqa: E731
    rows = []
    for f in sorted(files, key=key):
        delta, xs, seed = key(f)
        try:
            rows.append(check_one(tools, series_path(a.series, f), delta, xs, int(seed), expected))
        except ToolError as e:
            sys.exit(f"transition_check: {f}: {e}")
    rel = lambda p: os.path.relpath(os.path.abspath(p), REPO)  # noqa: E731
    write_table(a.out, "transition_check: jamlines transitions' second-transition criterion on the kept series",
                COLUMNS, rows, digits=6, notes=[
                    f"made by: scripts/transition_check.py --series {rel(a.series)} --expected {rel(a.expected)} "
                    f"--out {rel(a.out)}",
                    f"commit: {git_commit()}",
                    "criterion (jamlines transitions --help): an n_S peak above the first transition is a second "
                    "transition when it passes all five tests: (1) significant, (2) resolved from the first, "
                    "(3) small particles mostly rattlers at the first transition, (4) joining far more slowly just "
                    "above it than at the peak, (5) the peak carrying most of the later rise of n_S"])
    bad = [r for r in rows if r[6] != 1]
    for r in rows:
        print(f"{r[0]:<16} seed {r[3]}: expected {r[4] if r[4] is not None else 'NA'}, found {r[5]}"
              f"  (failed: {r[-1]})")
    print(f"transition_check: {len(rows) - len(bad)}/{len(rows)} series agree; table in {rel(a.out)}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
