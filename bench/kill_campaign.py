#!/usr/bin/env python3
"""kill_campaign: SIGKILL jamlines-produce at random moments, check what it left, resume it.

Each kill starts the run afresh, pauses it at the named moments of one region
(formats/test_point.hpp: frame writes, checkpoint writes, neighbour-list builds, or none)
so that a random kill lands there most of the time, and kills it. Then the file must open
in jamlines (info, series), h5py (every dataset read) and MDAnalysis' H5MD reader with only
complete frames: every frame it shows equal, to the bit, to the uninterrupted run's. Then
--resume (itself killed once while it rebuilds the file, for the "resume" region) must end
with every dataset equal to the uninterrupted run's.

Usage: bench/kill_campaign.py [--kills 50] [--seed 1] [--bin build/bin] [--table FILE]
Exit status 0 when every kill passed. /usr/bin/python3 (Debian's h5py, MDAnalysis).
"""
import argparse
import os
import random
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import warnings

import numpy as np
import h5py

try:
    warnings.simplefilter("ignore")
    from MDAnalysis.coordinates.H5MD import H5MDReader
except ImportError:  # reported in the table: MDAnalysis not checked
    H5MDReader = None

# region -> (JAMLINES_TEST_PAUSE, extra options): the pause makes that region long.
REGIONS = {
    "frame": ("frame:3000", []),
    "checkpoint": ("checkpoint:3000", ["--checkpoint-interval", "0.02"]),
    "list": ("list:1000", []),
    "random": (None, []),
    "rebuild": ("rebuild:300000", []),  # killed inside the writer's rebuild (first frame or trace sample)
    "resume": (None, []),  # a random kill, then the resume killed inside its rebuild of the file
}


def run_args(args, out):
    return ["--n", str(args.n), "--delta", "0.41", "--xs", "0.3", "--seed", "3", "--time-scale", args.time_scale,
            "-o", out, "--quiet"]


def same(a, b):
    return a.shape == b.shape and a.dtype == b.dtype and a.tobytes() == b.tobytes()


def datasets(f):
    out = {}
    f.visititems(lambda name, obj: out.__setitem__(name, obj) if isinstance(obj, h5py.Dataset) else None)
    return out


def check_h5py(path, ref):
    """Every dataset readable; T = position's rows; every frame shown equals the reference's."""
    with h5py.File(path, "r") as f, h5py.File(ref, "r") as r:
        ds = datasets(f)
        for name, d in ds.items():
            d[()]  # reads it whole
        t = f["particles/all/position/value"].shape[0]
        for name, d in ds.items():
            if name not in r:
                return None, f"{name} not in the reference"
            want = r[name]
            if d.shape[1:] != want.shape[1:]:
                return None, f"{name} shape {d.shape}"
            if d.ndim == 0 or name.startswith("particles/all/species") or name.startswith("particles/all/radius"):
                if not same(d[()], want[()]):
                    return None, f"{name} differs"
                continue
            rows = d.shape[0]
            if not name.startswith("jamlines/") and rows < t:
                return None, f"{name} has {rows} rows, position {t}"
            if rows > want.shape[0] or not same(d[:rows], want[:rows]):
                return None, f"{name}: a row differs from the uninterrupted run"
    return t, ""


def check_mdanalysis(path, t):
    if H5MDReader is None:
        return "n/a"
    if t == 0:
        return "n/a (0 frames: its reader opens no empty trajectory)"
    r = H5MDReader(path, convert_units=False)
    try:
        if r.n_frames != t:
            return f"MDAnalysis counts {r.n_frames} frames, h5py {t}"
        with h5py.File(path, "r") as f:
            pos = f["particles/all/position/value"]
            seen = 0
            for ts in r:
                if not np.array_equal(ts.positions, pos[ts.frame].astype(np.float32)):
                    return f"MDAnalysis frame {ts.frame} differs"
                seen += 1
            if seen != t:
                return f"MDAnalysis iterates {seen} of its {t} frames"
    finally:
        r.close()
    return "ok"


def check_jamlines(args, path, work):
    for cmd in (["info", path], ["series", path, "-o", os.path.join(work, "series.tsv"), "--threads", "1"]):
        p = subprocess.run([os.path.join(args.bin, "jamlines")] + cmd, capture_output=True, text=True)
        if p.returncode != 0:
            return f"jamlines {cmd[0]}: {p.stderr.strip()}"
    return "ok"


def identical(path, ref):
    with h5py.File(path, "r") as f, h5py.File(ref, "r") as r:
        a, b = datasets(f), datasets(r)
        if set(a) != set(b):
            return f"datasets differ: {sorted(set(a) ^ set(b))}"
        for name in a:
            if not same(a[name][()], b[name][()]):
                return f"{name} differs"
    return "identical"


def spawn(args, out, pause, extra, point_file, resume=False):
    env = dict(os.environ)
    env.pop("JAMLINES_TEST_PAUSE", None)
    if pause:
        env["JAMLINES_TEST_PAUSE"] = pause
    env["JAMLINES_TEST_POINT_FILE"] = point_file
    cmd = [os.path.join(args.bin, "jamlines-produce")] + run_args(args, out) + extra + (["--resume"] if resume else [])
    return subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)


def where(point_file):
    try:
        with open(point_file) as f:
            return f.read().strip() or "-"
    except OSError:
        return "-"


def kill_at_point(proc, point_file, point, timeout):
    """Kills `proc` while it is paused at `point`; False when it ended first."""
    t0 = time.monotonic()
    while where(point_file) != "in " + point and proc.poll() is None and time.monotonic() - t0 < timeout:
        time.sleep(0.002)
    if proc.poll() is not None:
        return False
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    return True


def frames_of(path):
    try:
        with h5py.File(path, "r") as f:
            return f["particles/all/position/value"].shape[0]
    except Exception:  # being rebuilt, or not there yet
        return -1


def wait_for_frames(proc, path, frames):
    while proc.poll() is None and frames_of(path) < frames:
        time.sleep(0.02)


def one_kill(args, i, region, rng, ref, ref_frames, work):
    out = os.path.join(work, f"k{i}.h5")
    point_file = os.path.join(work, f"k{i}.point")
    pause, extra = REGIONS[region]
    proc = spawn(args, out, pause, extra, point_file)
    t0 = time.monotonic()
    while not os.path.exists(out + ".ckpt") and proc.poll() is None and time.monotonic() - t0 < 120:
        time.sleep(0.002)
    if region == "rebuild":
        # The rebuild that allocates the frames, at the first frame (after the first checkpoint).
        kill_at_point(proc, point_file, "rebuild:written", 120)
    else:
        # Anywhere in the run: once it has written a random share of its frames (read as a
        # reader would, while it writes), a random moment later.
        wait_for_frames(proc, out, int(rng.uniform(0.0, 0.95) * ref_frames))
        time.sleep(rng.uniform(0.0, 0.05))
    if proc.poll() is not None and proc.returncode != -signal.SIGKILL:
        return dict(region=region, where="finished before the kill", frames="-", jamlines="-", h5py="-",
                    mdanalysis="-", resume="-", ok=None)
    if proc.poll() is None:
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    row = dict(region=region, where=where(point_file))
    t, why = check_h5py(out, ref)
    row["frames"] = t if t is not None else "-"
    row["h5py"] = "ok" if t is not None else why
    row["jamlines"] = check_jamlines(args, out, work)
    row["mdanalysis"] = check_mdanalysis(out, t) if t is not None else "-"
    finished = False
    if region == "resume" and os.path.exists(out + ".ckpt"):
        # The resume rebuilds the file when the kill left frames after the checkpoint:
        # killed there (the copy written, not yet renamed), the file must still be whole.
        p = spawn(args, out, "rebuild:2000000", [], point_file, resume=True)
        if kill_at_point(p, point_file, "rebuild:written", 60):
            row["where"] += "; resume killed in rebuild:written"
            t2, why2 = check_h5py(out, ref)
            if t2 is None:
                row["h5py"] += "; after the resume's kill: " + why2
        else:
            finished = p.returncode == 0
            row["where"] += "; resume rebuilt nothing"
    if not finished:
        p = subprocess.run([os.path.join(args.bin, "jamlines-produce")] + run_args(args, out) + ["--resume"],
                           capture_output=True, text=True)
        row["resume"] = identical(out, ref) if p.returncode == 0 else "resume failed: " + p.stderr.strip()
    else:
        row["resume"] = identical(out, ref)
    row["ok"] = all(row[k] == "ok" or row[k].startswith("n/a") for k in ("h5py", "jamlines", "mdanalysis")) and \
        row["resume"] == "identical"
    for suffix in ("", ".ckpt", ".tmp", ".ckpt.tmp"):
        try:
            os.remove(out + suffix)
        except OSError:
            pass
    return row


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--kills", type=int, default=50)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--bin", default=os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "build", "bin"))
    ap.add_argument("--n", type=int, default=400)
    ap.add_argument("--time-scale", default="0.015")
    ap.add_argument("--table", help="write the result table (markdown) here")
    args = ap.parse_args()
    rng = random.Random(args.seed)
    work = tempfile.mkdtemp(prefix="jamlines_kill_")
    try:
        ref = os.path.join(work, "ref.h5")
        subprocess.run([os.path.join(args.bin, "jamlines-produce")] + run_args(args, ref), check=True)
        ref_frames = frames_of(ref)
        regions = list(REGIONS)
        rows = []
        i = 0
        while sum(r["ok"] is not None for r in rows) < args.kills and i < 3 * args.kills:
            row = one_kill(args, i, regions[i % len(regions)], rng, ref, ref_frames, work)
            rows.append(row)
            i += 1
            print(f"{i - 1:3d} {row['region']:<10} {row['where']:<40} frames {row['frames']!s:>4}  jamlines {row['jamlines']}  "
                  f"h5py {row['h5py']}  MDAnalysis {row['mdanalysis']}  resume {row['resume']}", flush=True)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    killed = [r for r in rows if r["ok"] is not None]
    bad = [r for r in killed if not r["ok"]]
    summary = f"{len(killed)} kills, {len(killed) - len(bad)} passed, {len(bad)} failed ({len(rows) - len(killed)} runs ended before their kill)"
    print(summary)
    if args.table:
        commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                                cwd=os.path.dirname(os.path.abspath(__file__))).stdout.strip()
        with open(args.table, "w") as f:
            f.write("# Kill campaign: SIGKILL of jamlines-produce at random moments\n\n")
            f.write(f"Command: `{' '.join(['bench/kill_campaign.py'] + sys.argv[1:])}`  \nCommit: {commit}  \n")
            f.write(f"Run: `jamlines-produce {' '.join(run_args(args, 'OUT'))}`  \n")
            f.write("Regions: the run paused (JAMLINES_TEST_PAUSE) at the named points of frame writes, checkpoint writes "
                    "or neighbour-list builds, so that the kill lands there mostly, once a random share of its frames "
                    "is written; random: no pause; rebuild: killed inside the rebuild that allocates the frames (its "
                    "first frame); resume: a random kill, then the resume killed inside its rebuild of the file. Where: the last point the run passed "
                    "(`in X`: paused at X when killed).\n\n")
            f.write(f"**{summary}.**\n\n")
            f.write("| # | region | where | frames left | jamlines | h5py | MDAnalysis | resume vs uninterrupted |\n")
            f.write("|---|---|---|---|---|---|---|---|\n")
            for i, r in enumerate(rows):
                f.write(f"| {i} | {r['region']} | {r['where']} | {r['frames']} | {r['jamlines']} | {r['h5py']} | "
                        f"{r['mdanalysis']} | {r['resume']} |\n")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
