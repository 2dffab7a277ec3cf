#!/usr/bin/python3
"""sweep.py: run jamlines-produce and the analysis (series, transitions, fits, moduli) over a grid
of (delta, X_S, seed), one directory per point, resumable, and collect sweep.tsv.

Runs under /usr/bin/python3 (Debian's numpy and h5py; a `python3` earlier on PATH may lack them).

    sweep.py --deltas 0.15,0.41,0.73 --xs 0.1,0.2,0.3,0.4 --n 2000 --time-scale 0.05 \\
             --seeds 1 --jobs 2 --out sweep/

Each point directory OUT/delta<d>_xs<x>_seed<s>/ holds point.json (its parameters), run.h5,
trace.tsv, series.tsv, transitions.json, fit_<Q>.json, modulus.json and status.json. A stage
whose output exists is skipped, so running the same command again continues an interrupted
sweep (the producer resumes from its checkpoint). A failing point is reported with its error
and the sweep goes on; exit status 1 when any point failed, 2 for a usage error, 130 when
interrupted. See scripts/README_scripts.md.
"""

import argparse
import concurrent.futures as cf
import math
import os
import signal
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from jamlines_py import pipeline, sweeprow  # noqa: E402
from jamlines_py.tables import write_table  # noqa: E402
from jamlines_py.tools import RUNNING, ToolError, Tools, default_bin_dir, read_json, write_json  # noqa: E402

PROG = "sweep.py"
TIME = "/usr/bin/time"  # Debian's GNU time (scripts/setup.sh installs it)


class UsageError(Exception):
    pass


class Refused(Exception):
    """The point's directory belongs to other parameters: left untouched."""


def float_list(text, flag, lo, hi, lo_open=False):
    out = []
    for part in text.split(","):
        part = part.strip()
        if not part:
            continue
        try:
            x = float(part)
        except ValueError:
            raise UsageError(f"{flag}: '{part}' is not a number") from None
        if not math.isfinite(x) or x > hi or x < lo or (lo_open and x <= lo):
            raise UsageError(f"{flag}: {part} is outside {'(' if lo_open else '['}{lo:g}, {hi:g}]")
        if x not in out:
            out.append(x)
    if not out:
        raise UsageError(f"{flag}: no values")
    return out


def seed_list(text):
    """'1', '1,2,5' or '1-4' (inclusive range)."""
    out = []
    for part in text.split(","):
        part = part.strip()
        if not part:
            continue
        try:
            if "-" in part[1:]:
                a, b = part.split("-", 1)
                vals = range(int(a), int(b) + 1)
                if not vals:
                    raise ValueError
            else:
                vals = [int(part)]
        except ValueError:
            raise UsageError(f"--seeds: '{part}' is not a seed or a range A-B") from None
        for s in vals:
            if s < 0:
                raise UsageError(f"--seeds: {s} is negative")
            if s not in out:
                out.append(s)
    if not out:
        raise UsageError("--seeds: no values")
    return out


def point_name(delta, xs, seed):
    return f"delta{delta:g}_xs{xs:g}_seed{seed}"


def point_params(args, delta, xs, seed):
    return {"delta": delta, "x_s_requested": xs, "seed": seed, "n": args.n, "time_scale": args.time_scale,
            "produce_args": list(args.produce_arg)}


def produce_command(tools, args, p, h5):
    cmd = [tools.produce, "--n", str(p["n"]), "--delta", repr(p["delta"]), "--xs", repr(p["x_s_requested"]),
           "--seed", str(p["seed"]), "--time-scale", repr(p["time_scale"]), "-o", h5, "--threads",
           str(args.threads), "--quiet"]
    return cmd + list(p["produce_args"])


def timed(cmd, path):
    """cmd under GNU time, which appends 'elapsed user system' seconds to path (summed
    over a resumed producer's sessions by sweeprow.cpu_seconds); cmd itself without it."""
    if not os.path.exists(TIME):
        return cmd
    return [TIME, "-a", "-o", path, "-f", "%e %U %S"] + cmd


def run_point(tools, args, out_dir, delta, xs, seed):
    """Runs every missing stage of one point. Returns (name, status, error, stages_run, seconds)."""
    name = point_name(delta, xs, seed)
    d = os.path.join(out_dir, name)
    t0 = time.monotonic()
    ran = 0
    status_path = os.path.join(d, "status.json")
    prev = {}
    try:
        os.makedirs(d, exist_ok=True)
        if os.path.exists(status_path):
            try:
                prev = read_json(status_path)
            except ToolError:
                prev = {}
        want = point_params(args, delta, xs, seed)
        pj = os.path.join(d, "point.json")
        if os.path.exists(pj):
            have = read_json(pj)
            diff = [k for k in want if have.get(k) != want[k]]
            if diff:
                k = diff[0]
                raise Refused(
                    f"point: {pj} was made with {k} = {have.get(k)!r}, this sweep asks {want[k]!r}: "
                    "use another --out or delete that directory")
        else:
            write_json(pj, want)
        files = pipeline.RunFiles(d, h5=os.path.join(d, "run.h5"))
        stamp = os.path.join(d, "produce.done")
        have_outputs = os.path.exists(files.series) and os.path.exists(files.trace)
        if not (os.path.exists(stamp) and (os.path.exists(files.h5) or have_outputs)):
            cmd = produce_command(tools, args, want, files.h5)
            if os.path.exists(files.h5):
                cmd.append("--resume" if os.path.exists(files.h5 + ".ckpt") else "--force")
            try:
                tools.run(timed(cmd, os.path.join(d, "produce.time")))
            except ToolError as e:
                raise pipeline.StageError(f"produce: {e}") from None
            with open(stamp, "w") as f:
                f.write(" ".join(cmd) + "\n")
            ran += 1
            # A new trajectory invalidates whatever was derived from an older one.
            for stale in [files.trace, files.series, files.transitions, files.modulus] + \
                    [files.fit(q) for q in pipeline.FIT_QUANTITIES]:
                if os.path.exists(stale):
                    os.remove(stale)
        ran += pipeline.analyse(files, tools, threads=args.threads)
        if args.drop_h5 and os.path.exists(files.h5):
            os.remove(files.h5)
        status, error = "ok", None
    except Refused as e:
        return name, "refused", str(e), 0, time.monotonic() - t0
    except pipeline.StageError as e:
        status, error = "failed", str(e)
    except OSError as e:
        status, error = "failed", f"{e.filename or d}: {e.strerror}"
    seconds = time.monotonic() - t0
    wall = (prev.get("wall_s") or 0.0) + (seconds if ran or status != "ok" else 0.0)
    try:
        write_json(status_path, {"status": status, "error": error, "wall_s": wall})
    except OSError:
        pass
    return name, status, error, ran, seconds


def collect(out_dir, names=None, refused=None):
    """Writes OUT/sweep.tsv from the point directories (all of them when names is None); points
    in `refused` (name -> error) are listed as failed with that error."""
    refused = refused or {}
    if names is None:
        names = sorted(n for n in os.listdir(out_dir) if os.path.exists(os.path.join(out_dir, n, "point.json")))
    rows = []
    for n in names:
        d = os.path.join(out_dir, n)
        try:
            info = read_json(os.path.join(d, "point.json"))
        except ToolError as e:
            print(f"{PROG}: skipping {d}: {e}", file=sys.stderr)
            continue
        st = {"status": "failed", "error": "never finished (no status.json)", "wall_s": None}
        if os.path.exists(os.path.join(d, "status.json")):
            try:
                st = read_json(os.path.join(d, "status.json"))
            except ToolError as e:
                st = {"status": "failed", "error": str(e)}
        info = dict(info, **st)
        if n in refused:
            info.update(status="failed", error=refused[n])
        files = pipeline.RunFiles(d, h5=os.path.join(d, "run.h5"))
        try:
            r = sweeprow.row(d, files, info)
        except (ToolError, OSError, ValueError, KeyError) as e:
            info.update(status="failed", error=f"collect: {e}")
            r = sweeprow.row(d, pipeline.RunFiles(os.path.join(d, "-missing-")), info)
            r[0] = n
        rows.append(r)
    cols = sweeprow.columns()
    idx = {c[0]: i for i, c in enumerate(cols)}
    rows.sort(key=lambda r: (r[idx["delta"]] or 0, r[idx["x_s_requested"]] or 0, r[idx["seed"]] or 0))
    path = os.path.join(out_dir, "sweep.tsv")
    write_table(path, "jamlines sweep: one row per (delta, X_S, seed) point (scripts/sweep.py)", cols, rows,
                notes=["transitions on the unloading branch; quantities at a transition from the jammed side "
                       "(jamlines transitions); fits P = P0 (phi - phi_J)^a above the first transition "
                       "(jamlines fit, plateau choice); K at phi_J + 0.01 (jamlines modulus)",
                       "suffix _1 / _2: first / second transition; NA: no such value (e.g. no second transition)"])
    return path, rows


def fmt_duration(s):
    if s is None or not math.isfinite(s):
        return "?"
    s = int(round(s))
    return f"{s // 3600}h{s % 3600 // 60:02d}m" if s >= 3600 else (f"{s // 60}m{s % 60:02d}s" if s >= 60 else f"{s}s")


def main(argv=None):
    ap = argparse.ArgumentParser(prog=PROG, description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog="Extra producer options: --produce-arg=--period=6000 (repeatable).")
    ap.add_argument("--deltas", help="size ratios r_S/r_L, comma-separated, in (0, 1]")
    ap.add_argument("--xs", help="volume concentrations X_S of small particles, comma-separated, in [0, 1]")
    ap.add_argument("--n", type=int, default=2000, help="particles per run (default 2000; the paper: 6000)")
    ap.add_argument("--time-scale", type=float, default=1.0,
                    help="factor on every protocol duration (default 1 = the paper's T ~ 12000; < 1 is quicker)")
    ap.add_argument("--seeds", default="1", help="seeds: '1', '1,2,3' or '1-3' (default 1)")
    ap.add_argument("--jobs", type=int, default=1, help="points run at the same time (default 1)")
    ap.add_argument("--threads", type=int, default=1, help="OpenMP threads per point (default 1)")
    ap.add_argument("--out", required=True, help="sweep directory (created; reused to resume)")
    ap.add_argument("--bin", default=None, help="directory of jamlines and jamlines-produce (default ./build/bin)")
    ap.add_argument("--produce-arg", action="append", default=[], metavar="ARG",
                    help="extra argument passed to jamlines-produce, e.g. --produce-arg=--period=6000")
    ap.add_argument("--drop-h5", action="store_true",
                    help="delete run.h5 once trace.tsv and series.tsv exist (saves disk; no re-analysis)")
    ap.add_argument("--collect-only", action="store_true", help="only rewrite OUT/sweep.tsv from every point in OUT")
    ap.add_argument("-q", "--quiet", action="store_true", help="no progress lines")
    args = ap.parse_args(argv)

    try:
        if args.collect_only:
            if not os.path.isdir(args.out):
                raise UsageError(f"--out: {args.out} is not a directory")
            path, rows = collect(args.out)
            failed = sum(1 for r in rows if r[1] != "ok")
            print(f"{PROG}: wrote {path} ({len(rows)} points, {failed} failed)", file=sys.stderr)
            return 1 if failed else 0
        if args.deltas is None or args.xs is None:
            raise UsageError("--deltas and --xs are required (or --collect-only)")
        deltas = float_list(args.deltas, "--deltas", 0.0, 1.0, lo_open=True)
        xss = float_list(args.xs, "--xs", 0.0, 1.0)
        seeds = seed_list(args.seeds)
        if args.n < 2:
            raise UsageError(f"--n: {args.n} is below 2")
        if not (args.time_scale > 0 and math.isfinite(args.time_scale)):
            raise UsageError(f"--time-scale: {args.time_scale} must be a positive number")
        if args.jobs < 1 or args.threads < 1:
            raise UsageError("--jobs and --threads must be >= 1")
        tools = Tools(args.bin or default_bin_dir())
        why = tools.check(need_producer=True)
        if why:
            raise UsageError(why)
        os.makedirs(args.out, exist_ok=True)
    except UsageError as e:
        print(f"{PROG}: error: {e}", file=sys.stderr)
        return 2
    except OSError as e:
        print(f"{PROG}: error: {args.out}: {e.strerror}", file=sys.stderr)
        return 2

    # SIGTERM (a batch system, kill PID) stops the sweep the way Ctrl-C does.
    def on_term(signum, frame):
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, on_term)
    grid = [(d, x, s) for d in deltas for x in xss for s in seeds]
    total = len(grid)
    if not args.quiet:
        print(f"{PROG}: {total} point{'s' if total != 1 else ''} ({len(deltas)} delta x {len(xss)} X_S x {len(seeds)} seeds), N = {args.n}, "
              f"time scale {args.time_scale:g}, {args.jobs} jobs x {args.threads} threads, into {args.out}",
              file=sys.stderr)
    t0 = time.monotonic()
    done = failed = worked = 0
    work_seconds = 0.0
    results = {}
    interrupted = False
    with cf.ThreadPoolExecutor(max_workers=args.jobs) as ex:
        futs = {ex.submit(run_point, tools, args, args.out, *g): g for g in grid}
        try:
            for fut in cf.as_completed(futs):
                name, status, error, ran, seconds = fut.result()
                results[name] = (status, error)
                done += 1
                failed += status != "ok"
                if ran:
                    worked += 1
                    work_seconds += seconds
                if not args.quiet:
                    elapsed = time.monotonic() - t0
                    left = total - done
                    # Points that ran took work_seconds / worked each; args.jobs run at once.
                    eta = work_seconds / worked * left / args.jobs if worked else None
                    what = (f"ok in {seconds:.1f} s ({ran} stages)" if ran else "ok (already done)") \
                        if status == "ok" else f"FAILED: {error}"
                    print(f"{PROG}: [{done}/{total}] {name}: {what} | {failed} failed, elapsed "
                          f"{fmt_duration(elapsed)}, ETA {fmt_duration(eta) if left else '0s'}", file=sys.stderr)
        except KeyboardInterrupt:
            interrupted = True
            print(f"\n{PROG}: interrupted: stopping the running points (the producer writes its checkpoint; "
                  "run the same command again to continue)", file=sys.stderr)
            for f in futs:
                f.cancel()
            RUNNING.interrupt_all()
    refused = {n: e for n, (st, e) in results.items() if st == "refused"}
    path, rows = collect(args.out, [point_name(*g) for g in grid], refused)
    failed = sum(1 for r in rows if r[1] != "ok")
    if not args.quiet:
        print(f"{PROG}: wrote {path}: {len(rows)} point{'s' if len(rows) != 1 else ''}, {failed} failed, {fmt_duration(time.monotonic() - t0)}",
              file=sys.stderr)
    if interrupted:
        return 130
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
