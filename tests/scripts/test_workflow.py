#!/usr/bin/python3
"""test_workflow: workflow/Snakefile run by snakemake itself on a micro grid (N = 200, a protocol
100 times faster than the paper's): a dry run makes nothing and declares resources; a point
directory made with other parameters is refused while --keep-going finishes the other point, and
sweep.tsv lists both; an interrupted producer resumes from its checkpoint; a finished sweep has
nothing left to do.

    test_workflow.py BIN_DIR        (exit 77 = skipped: snakemake missing)
"""

import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, os.path.join(ROOT, "scripts"))

from jamlines_py.tables import read_table  # noqa: E402

SNAKEFILE = os.path.join(ROOT, "workflow", "Snakefile")
FAILURES = []


def check(cond, what):
    print(("ok   " if cond else "FAIL ") + what, flush=True)
    if not cond:
        FAILURES.append(what)


def snakemake(cfg, *extra, wait=True):
    cmd = ["snakemake", "--snakefile", SNAKEFILE, "--configfile", cfg, "--cores", "2", "--nocolor"] + list(extra)
    if not wait:
        return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                                start_new_session=True, cwd=os.path.dirname(cfg))
    t0 = time.monotonic()
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, cwd=os.path.dirname(cfg))
    print(f"$ snakemake {' '.join(extra)} -> {p.returncode} ({time.monotonic() - t0:.1f} s)", flush=True)
    return p


def write_config(path, **kw):
    with open(path, "w") as f:
        json.dump(kw, f)
    return path


def main():
    if len(sys.argv) != 2:
        print("usage: test_workflow.py BIN_DIR", file=sys.stderr)
        return 2
    if not shutil.which("snakemake"):
        print("test_workflow: snakemake not found (bash scripts/setup.sh installs it): skipped")
        return 77
    bin_dir = os.path.abspath(sys.argv[1])
    tmp = tempfile.mkdtemp(prefix="jamlines-test-workflow-")
    try:
        out = os.path.join(tmp, "sweep")
        base = dict(out=out, bin=bin_dir, deltas=[0.41], xs=[0.1, 0.3], seeds="1", n=200, time_scale=0.01,
                    figures=False)
        cfg = write_config(os.path.join(tmp, "grid.json"), **base)

        # A dry run lists every stage of both points, with the resources a scheduler needs.
        p = snakemake(cfg, "--dry-run")
        check(p.returncode == 0, "dry run exits 0")
        check("produce" in p.stdout and "sweep_tsv" in p.stdout and "runtime=" in p.stdout and "mem_mb=" in p.stdout,
              "dry run lists the rules with runtime and mem_mb")
        check(not any(os.path.exists(os.path.join(out, d, "point.json"))
                      for d in ("delta0.41_xs0.1_seed1", "delta0.41_xs0.3_seed1")), "dry run makes no point")

        # One point's directory belongs to other parameters: refused (untouched), the other runs.
        alien = os.path.join(out, "delta0.41_xs0.1_seed1")
        os.makedirs(alien)
        alien_json = dict(delta=0.41, x_s_requested=0.1, seed=1, n=300, time_scale=0.01, produce_args=[])
        with open(os.path.join(alien, "point.json"), "w") as f:
            json.dump(alien_json, f)
        p = snakemake(cfg, "--keep-going")
        check(p.returncode != 0, "a refused point makes the run fail")
        check("was made with n = 300" in p.stdout, "the refusal names the parameter")
        check(os.listdir(alien) == ["point.json"], "the refused directory is left untouched")
        st = json.load(open(os.path.join(out, "delta0.41_xs0.3_seed1", "status.json")))
        check(st["status"] == "ok", "--keep-going finishes the other point")
        t = read_table(os.path.join(out, "sweep.tsv"))
        check(len(t) == 2, "sweep.tsv lists both points")
        if len(t) == 2:
            check(t["status"] == ["failed", "ok"] and "n = 300" in t["error"][0],
                  "sweep.tsv: the refused point failed with its reason, the other ok")
        shutil.rmtree(alien)

        # An interrupted producer resumes from its checkpoint.
        cfg2 = write_config(os.path.join(tmp, "grid2.json"), **dict(base, xs=[0.2], time_scale=0.15))
        point = os.path.join(out, "delta0.41_xs0.2_seed1")
        proc = snakemake(cfg2, wait=False)
        for _ in range(600):
            if os.path.exists(os.path.join(point, "run.h5")) or proc.poll() is not None:
                break
            time.sleep(0.05)
        time.sleep(0.5)
        os.killpg(proc.pid, signal.SIGINT)
        proc.communicate()
        ckpt = os.path.exists(os.path.join(point, "run.h5.ckpt"))
        check(ckpt and not os.path.exists(os.path.join(point, "produce.done")),
              "Ctrl-C leaves the producer's checkpoint, no produce.done")
        st = json.load(open(os.path.join(point, "status.json"))) if os.path.exists(
            os.path.join(point, "status.json")) else {}
        check(st.get("status") == "failed" and "checkpoint" in (st.get("error") or ""),
              f"status.json records the interruption ({st.get('error')})")
        p = snakemake(cfg2, "--keep-going")
        check(p.returncode == 0, "the second run finishes")
        done = open(os.path.join(point, "produce.done")).read() if os.path.exists(
            os.path.join(point, "produce.done")) else ""
        check(done.rstrip().endswith("--resume"), "the producer resumed (--resume)")
        st = json.load(open(os.path.join(point, "status.json")))
        check(st["status"] == "ok" and st["error"] is None, "the resumed point is ok")
        sessions = [x for x in open(os.path.join(point, "produce.time")) if len(x.split()) == 3]
        check(len(sessions) == 2, "produce.time has both producer sessions")

        # A failed cluster job loses every output of its group (produce.done too): a run.h5 that
        # the producer finished is kept, not simulated again.
        for f in os.listdir(point):
            if f not in ("point.json", "run.h5", "produce.finished", "produce.time", "stages.log", "status.json"):
                os.remove(os.path.join(point, f))
        p = snakemake(cfg2, "--keep-going")
        check(p.returncode == 0 and "kept" in open(os.path.join(point, "produce.done")).read(),
              "a finished run.h5 without produce.done is kept")
        sessions = [x for x in open(os.path.join(point, "produce.time")) if len(x.split()) == 3]
        check(len(sessions) == 2 and json.load(open(os.path.join(point, "status.json")))["status"] == "ok",
              "no third producer session; the point is ok")

        # Finished: nothing to do; sweep.tsv (of the first grid) holds both points.
        p = snakemake(cfg, "--keep-going")
        check(p.returncode == 0 and "delta0.41_xs0.1_seed1" in open(os.path.join(out, "sweep.tsv")).read(),
              "the first grid finishes once the alien directory is gone")
        p = snakemake(cfg, "--dry-run")
        check("Nothing to be done" in p.stdout, "a finished sweep has nothing to do")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    if FAILURES:
        print(f"test_workflow: {len(FAILURES)} checks failed")
        return 1
    print("test_workflow: all checks passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
