#!/usr/bin/python3
"""sweep.py: a grid of (delta, X_S, seed) run by the Snakemake workflow workflow/Snakefile (produce,
series, transitions, fits, moduli per point), one directory per point, then OUT/sweep.tsv.

Runs under /usr/bin/python3 (Debian's numpy, h5py and snakemake; a `python3` earlier on PATH may
lack them).

    sweep.py --deltas 0.15,0.41,0.73 --xs 0.1,0.2,0.3,0.4 --n 2000 --time-scale 0.05 \\
             --seeds 1 --jobs 2 --out sweep/

A thin front end: it checks the flags, writes them as the workflow's config and runs snakemake
in OUT with --keep-going (skipping finished stages, resuming an interrupted producer from its
checkpoint, recording each failed point's error and going on with the others), then writes
OUT/sweep.tsv with every point of the grid and prints each point's outcome. Each point directory
OUT/delta<d>_xs<x>_seed<s>/ holds point.json (its parameters), run.h5, trace.tsv, series.tsv,
transitions.json, fit_<Q>.json, modulus.json and status.json; one made with other parameters is
refused. Exit status 0 all ok, 1 some point failed, 2 usage error, 130 interrupted. See
scripts/README_scripts.md and workflow/README.md.
"""

import argparse
import json
import math
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

from jamlines_py import grid as G  # noqa: E402
from jamlines_py.collect import collect  # noqa: E402
from jamlines_py.tools import ToolError, Tools, default_bin_dir, read_json  # noqa: E402

PROG = "sweep.py"
SNAKEFILE = os.path.join(os.path.dirname(HERE), "workflow", "Snakefile")


class UsageError(Exception):
    pass


def snakemake_command():
    exe = shutil.which("snakemake") or ("/usr/bin/snakemake" if os.path.exists("/usr/bin/snakemake") else None)
    if exe:
        return [exe]
    try:
        import snakemake  # noqa: F401
    except ImportError:
        raise UsageError("snakemake not found (Debian's package `snakemake`: bash scripts/setup.sh installs it)") \
            from None
    return [sys.executable, "-m", "snakemake"]


def fmt_duration(s):
    if s is None or not math.isfinite(s):
        return "?"
    s = int(round(s))
    return f"{s // 3600}h{s % 3600 // 60:02d}m" if s >= 3600 else (f"{s // 60}m{s % 60:02d}s" if s >= 60 else f"{s}s")


def main(argv=None):
    ap = argparse.ArgumentParser(prog=PROG, description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog="Extra producer options: --produce-arg=--period=6000 (repeatable). "
                                        "Snakemake options: --snakemake-arg=--profile=workflow/profiles/slurm.")
    ap.add_argument("--deltas", help="size ratios r_S/r_L, comma-separated, in (0, 1]")
    ap.add_argument("--xs", help="volume concentrations X_S of small particles, comma-separated, in [0, 1]")
    ap.add_argument("--n", type=int, default=2000, help="particles per run (default 2000; the paper: 6000)")
    ap.add_argument("--time-scale", type=float, default=1.0,
                    help="factor on every protocol duration (default 1 = the paper's T ~ 12000; < 1 is quicker)")
    ap.add_argument("--seeds", default="1", help="seeds: '1', '1,2,3' or '1-3' (default 1)")
    ap.add_argument("--jobs", type=int, default=1,
                    help="points run at the same time (default 1): snakemake --cores JOBS x THREADS")
    ap.add_argument("--threads", type=int, default=1, help="OpenMP threads of `jamlines series` per point (default 1; the producer runs one)")
    ap.add_argument("--out", required=True, help="sweep directory (created; reused to resume)")
    ap.add_argument("--bin", default=None, help="directory of jamlines and jamlines-produce (default ./build/bin)")
    ap.add_argument("--produce-arg", action="append", default=[], metavar="ARG",
                    help="extra argument passed to jamlines-produce, e.g. --produce-arg=--period=6000")
    ap.add_argument("--drop-h5", action="store_true",
                    help="delete run.h5 once trace.tsv and series.tsv exist (saves disk; no re-analysis)")
    ap.add_argument("--collect-only", action="store_true", help="only rewrite OUT/sweep.tsv from every point in OUT")
    ap.add_argument("-n", "--dry-run", action="store_true", help="only show what snakemake would run")
    ap.add_argument("--snakemake-arg", action="append", default=[], metavar="ARG",
                    help="extra argument passed to snakemake, e.g. --snakemake-arg=--profile=workflow/profiles/slurm")
    ap.add_argument("-q", "--quiet", action="store_true", help="no progress lines")
    args = ap.parse_args(argv)

    try:
        if args.collect_only:
            if not os.path.isdir(args.out):
                raise UsageError(f"--out: {args.out} is not a directory")
            path, rows = collect(args.out, prog=PROG)
            failed = sum(1 for r in rows if r[1] != "ok")
            print(f"{PROG}: wrote {path} ({len(rows)} points, {failed} failed)", file=sys.stderr)
            return 1 if failed else 0
        if args.deltas is None or args.xs is None:
            raise UsageError("--deltas and --xs are required (or --collect-only)")
        deltas = G.float_list(args.deltas, "--deltas", 0.0, 1.0, lo_open=True)
        xss = G.float_list(args.xs, "--xs", 0.0, 1.0)
        seeds = G.seed_list(args.seeds)
        G.check_scalars(args.n, args.time_scale, args.threads)
        if args.jobs < 1:
            raise UsageError("--jobs and --threads must be >= 1")
        bin_dir = os.path.abspath(args.bin or default_bin_dir())
        why = Tools(bin_dir).check(need_producer=True)
        if why:
            raise UsageError(why)
        smk = snakemake_command()
        os.makedirs(args.out, exist_ok=True)
    except (UsageError, G.GridError) as e:
        print(f"{PROG}: error: {e}", file=sys.stderr)
        return 2
    except OSError as e:
        print(f"{PROG}: error: {args.out}: {e.strerror}", file=sys.stderr)
        return 2

    out = os.path.abspath(args.out)
    grid = [(d, x, s) for d in deltas for x in xss for s in seeds]
    names = [G.point_name(*g) for g in grid]
    refused = {}
    for g, name in zip(grid, names):
        why = G.refusal(os.path.join(out, name), G.point_params(*g, args.n, args.time_scale, args.produce_arg))
        if why:
            refused[name] = why
    config = {"out": out, "deltas": deltas, "xs": xss, "seeds": seeds, "n": args.n, "time_scale": args.time_scale,
              "produce_args": list(args.produce_arg), "threads": args.threads, "bin": bin_dir,
              "drop_h5": args.drop_h5, "figures": False, "diagram": False}
    total = len(grid)
    if not args.quiet:
        print(f"{PROG}: {total} point{'s' if total != 1 else ''} ({len(deltas)} delta x {len(xss)} X_S x "
              f"{len(seeds)} seeds), N = {args.n}, time scale {args.time_scale:g}, {args.jobs} jobs x "
              f"{args.threads} threads, into {args.out} (snakemake: {SNAKEFILE})", file=sys.stderr)
    fd, cfg_path = tempfile.mkstemp(prefix=".sweep-config-", suffix=".json", dir=out)
    with os.fdopen(fd, "w") as f:
        json.dump(config, f, indent=1)
    cmd = smk + ["--snakefile", SNAKEFILE, "--configfile", cfg_path, "--cores", str(args.jobs * args.threads),
                 "--keep-going", "--rerun-incomplete", "--nocolor"]
    if args.dry_run:
        cmd.append("--dry-run")
    if args.quiet:  # Snakemake's job and progress lines left out; errors stay
        cmd += ["--quiet", "all"]
    cmd += list(args.snakemake_arg)

    t0 = time.time()
    interrupted = False
    proc = None

    # Ctrl-C or SIGTERM (a batch system, kill PID) stops the sweep: snakemake and its jobs run in a
    # process group of their own, which gets SIGINT (even where this process was started with SIGINT
    # ignored, as `cmd &` does): the producer writes its checkpoint, snakemake cancels the rest
    # (scancel under a cluster profile), and the same command continues later.
    def stop(signum=None, frame=None):
        nonlocal interrupted
        interrupted = True
        if proc is not None and proc.poll() is None:
            try:
                os.killpg(proc.pid, signal.SIGINT)
            except OSError:
                pass

    def child_setup():
        signal.signal(signal.SIGINT, signal.SIG_DFL)

    signal.signal(signal.SIGTERM, stop)
    try:
        try:
            proc = subprocess.Popen(cmd, cwd=out, start_new_session=True, preexec_fn=child_setup)
        except OSError as e:
            print(f"{PROG}: error: cannot start snakemake: {e.strerror}", file=sys.stderr)
            return 2
        while True:
            try:
                rc = proc.wait()
                break
            except KeyboardInterrupt:
                stop()
    finally:
        os.remove(cfg_path)
    if interrupted:
        print(f"\n{PROG}: interrupted: the producer wrote its checkpoint; run the same command again to continue",
              file=sys.stderr)
    if args.dry_run:
        return 0 if rc == 0 else 1

    path, rows = collect(out, names, refused, prog=PROG)
    failed = 0
    for name in names:
        st_path = os.path.join(out, name, "status.json")
        try:
            st = read_json(st_path) if os.path.exists(st_path) else {"status": "failed", "error": "never finished"}
        except ToolError as e:
            st = {"status": "failed", "error": str(e)}
        if name in refused:
            st = {"status": "failed", "error": refused[name]}
        if st.get("status") != "ok":
            failed += 1
            what = f"FAILED: {st.get('error')}"
        elif os.path.getmtime(st_path) < t0:
            what = "ok (already done)"
        else:
            what = f"ok in {st.get('wall_s') or 0:.1f} s"
        if not args.quiet or st.get("status") != "ok":
            print(f"{PROG}: {name}: {what}", file=sys.stderr)
    if not args.quiet:
        print(f"{PROG}: wrote {path}: {len(rows)} point{'s' if len(rows) != 1 else ''}, {failed} failed, "
              f"{fmt_duration(time.time() - t0)}", file=sys.stderr)
    if interrupted:
        return 130
    if rc != 0 and not failed:
        print(f"{PROG}: snakemake exited with status {rc} (see its messages above)", file=sys.stderr)
        return 1
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
