#!/usr/bin/python3
"""diagram.py: the jamming diagram of a campaign: sweep points averaged over seeds, one row per
(delta, X_S, N, transition), and a per-delta summary (X_S*, X_S^o, the largest phi_J and K).

Runs under /usr/bin/python3 (Debian's numpy). Reads the point directories of one or more sweep
directories made by sweep.py (their JSON files, as sweep.tsv does; sweep.tsv itself is not read,
so a sweep still running or never collected is fine) and writes two commented TSV tables:

    scripts/diagram.py /work/runs/paper [MORE_SWEEP_DIRS] \\
        --out data/paper/diagram.tsv --summary data/paper/diagram_summary.tsv

Points without status ok or without transitions.json are left out and listed (stderr and the
header). Points of one (delta, X_S, N) must share the protocol (time scale, producer options).
See scripts/README_scripts.md, "diagram.py". Exit status 0, 1 (no usable point or inputs that
cannot be averaged), 2 (usage).
"""

import argparse
import os
import shlex
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from jamlines_py import diagram  # noqa: E402
from jamlines_py.tables import write_table  # noqa: E402

PROG = "diagram.py"
REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def git_commit():
    """Short HEAD, marked when the scripts (the only code this table depends on) differ from it;
    the tables it writes may be modified without marking it."""
    try:
        sha = subprocess.run(["git", "-C", REPO, "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                             check=True).stdout.strip()
        dirty = subprocess.run(["git", "-C", REPO, "status", "--porcelain", "--untracked-files=no", "--", "scripts"],
                               capture_output=True, text=True, check=True).stdout.strip()
        return sha + (" (with uncommitted changes in scripts/)" if dirty else "")
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def rel(p):
    a = os.path.abspath(p)
    r = os.path.relpath(a, REPO)
    return a if r.startswith("..") else r


def main(argv=None):
    ap = argparse.ArgumentParser(prog=PROG, description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("sweeps", nargs="+", metavar="SWEEP_DIR", help="sweep directories (point directories inside)")
    ap.add_argument("--out", default=os.path.join(REPO, "data", "paper", "diagram.tsv"),
                    help="the diagram table (default data/paper/diagram.tsv)")
    ap.add_argument("--summary", default=os.path.join(REPO, "data", "paper", "diagram_summary.tsv"),
                    help="the per-delta summary (default data/paper/diagram_summary.tsv)")
    ap.add_argument("--digits", type=int, default=7, help="significant digits (default 7)")
    ap.add_argument("-q", "--quiet", action="store_true", help="no list of left-out points on stderr")
    args = ap.parse_args(argv)
    if not 3 <= args.digits <= 17:
        print(f"{PROG}: error: --digits must be in [3, 17]", file=sys.stderr)
        return 2
    for d in args.sweeps:
        if not os.path.isdir(d):
            print(f"{PROG}: error: {d}: not a directory", file=sys.stderr)
            return 2
    try:
        pts, skipped = diagram.points(args.sweeps)
        groups, notes, dupes = diagram.group_points(pts)
    except diagram.DiagramError as e:
        print(f"{PROG}: error: {e}", file=sys.stderr)
        return 1
    skipped += dupes
    if not args.quiet:
        for d, why in skipped:
            print(f"{PROG}: left out {d}: {why}", file=sys.stderr)
    if not groups:
        print(f"{PROG}: error: no usable point in {', '.join(args.sweeps)}", file=sys.stderr)
        return 1
    rows = diagram.aggregate(groups)
    cmd = " ".join(shlex.quote(x) for x in
                   ["scripts/diagram.py"] + [rel(d) for d in args.sweeps] +
                   ["--out", rel(args.out), "--summary", rel(args.summary)] +
                   ([f"--digits={args.digits}"] if args.digits != 7 else []))
    commit = git_commit()
    used = sorted(p["dir"] for ps in groups.values() for p in ps)
    deltas = sorted({k[0] for k in groups})
    ns = sorted({k[2] for k in groups})
    common = [f"made by: {cmd}", f"commit: {commit}",
              f"inputs: {len(set(used))} points (runs) in {len(groups)} (delta, X_S, N) groups; deltas "
              f"{', '.join(f'{d:g}' for d in deltas)}; N {', '.join(str(n) for n in ns)}"]
    left = [f"left out: {rel(d)}: {why}" for d, why in skipped] or ["left out: none"]
    notes_d = common + [
        "one row per (delta, X_S, N, transition): mean and standard error over seeds (the runs); sem = sd(ddof=1)/"
        "sqrt(n) over the seeds holding a value, NA with one seed; NA = no value",
        "transition 2 rows exist where at least one seed found a second transition (jamlines transitions' criterion); "
        "their means are over those seeds (n_found); no transition-2 row: none of the n_seeds seeds has one",
        "quantities at a transition from its jammed side (frames phi_J < phi <= phi_J + 0.005 extrapolated back to "
        "phi_J, jamlines transitions); K parts at phi_J + 0.01 (jamlines modulus); units: lengths in 2 r_L, P and K "
        "in kappa_n / (2 r_L)",
        "X_S = 1 points are not shared between deltas: the small particles' damping and the units depend on delta",
    ] + notes + left + [
        "points used: " + ", ".join(rel(d) for d in sorted(set(used)))]
    write_table(args.out, "diagram: the jamming diagram, sweep points averaged over seeds (scripts/diagram.py)",
                diagram.columns(), rows, notes=notes_d, digits=args.digits)
    srows = diagram.summary(rows)
    write_table(args.summary, "diagram_summary: per delta and N, the ends of the second transition line and the "
                              "largest phi_J and K (scripts/diagram.py)",
                diagram.summary_columns(), srows, digits=5, notes=common + [
                    f"from {rel(args.out)}",
                    "X_S_o (X_S^o, paper Sec. III): the lower end of the second line; X_S_star (X_S*): its upper end, "
                    "where it meets the first line (above it both species jam together at the first transition). "
                    "The line is the grid X_S where at least half the seeds found a second transition; an end is "
                    "read where that share crosses 1/2, interpolated linearly between the two grid X_S that bracket "
                    "it; err_grid = half their distance, err_seeds = the share's standard error (a 0/1 per seed) "
                    "carried through the interpolation; when the line reaches the grid's end only a bound is known",
                    "X_S_star_from_n_S: a cross-check of X_S*, where the share of small particles in the first "
                    "transition's network, n_S, rises through 1/2 (defined at every delta, also without a second line)",
                    "phi_J_max_t, K_max_t: the largest seed mean on line t (1: first, 2: second transition) with its "
                    "sem; x_s_at_..._max_t: its X_S, err_grid half the distance to the neighbouring grid points, "
                    "err_seeds the farthest grid X_S whose mean + sem reaches the largest mean - its sem",
                ] + left)
    n1 = sum(1 for r in rows if r[6] == 1)
    n2 = len(rows) - n1
    print(f"{PROG}: wrote {rel(args.out)} ({len(rows)} rows: {n1} first-, {n2} second-transition; "
          f"{len(set(used))} runs, {len(skipped)} left out) and {rel(args.summary)}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
