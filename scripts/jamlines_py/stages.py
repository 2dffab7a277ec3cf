"""stages: one stage of one sweep point, as a job of workflow/Snakefile runs it
(`workflow/stage.py STAGE POINT_DIR ...`). The point's parameters come from its point.json.

    init         point.json (the point's parameters, from --point JSON)
    produce      jamlines-produce (under GNU time -> produce.time) -> run.h5, produce.done,
                 produce.finished (run.h5 there: --resume from run.h5.ckpt; kept when
                 produce.finished says the same command finished it; else --force)
    trace        run.h5 -> trace.tsv
    series       run.h5 -> series.tsv
    transitions  series.tsv -> transitions.json
    fit Q        series.tsv -> fit_Q.json
    modulus      series.tsv -> modulus.json
    summary      status.json: ok, wall time (and run.h5 deleted with --drop-h5)

Every stage appends its wall time to stages.log. A stage that fails writes status.json
(status failed, its one-line error, the wall time so far) before exiting 1, so a sweep run
with --keep-going records each point's error and goes on with the others."""

import argparse
import json
import os
import signal
import sys
import time

from . import pipeline
from .tools import RUNNING, ToolError, Tools, read_json, write_json

TIME = "/usr/bin/time"  # Debian's GNU time (scripts/setup.sh installs it)
STAGES = ("init", "produce", "trace", "series", "transitions", "fit", "modulus", "summary")


def produce_command(tools, p, h5):
    cmd = [tools.produce, "--n", str(p["n"]), "--delta", repr(p["delta"]), "--xs", repr(p["x_s_requested"]),
           "--seed", str(p["seed"]), "--time-scale", repr(p["time_scale"]), "-o", h5, "--quiet"]
    return cmd + list(p.get("produce_args", []))


def timed(cmd, path):
    """cmd under GNU time, which appends 'elapsed user system' seconds to path (summed over a
    resumed producer's sessions by sweeprow.cpu_seconds); cmd itself without it."""
    if not os.path.exists(TIME):
        return cmd
    return [TIME, "-a", "-o", path, "-f", "%e %U %S"] + cmd


def _log_path(d):
    return os.path.join(d, "stages.log")


def log_stage(d, stage, seconds, status):
    """Appends 'stage seconds status' to stages.log; the first line carries the wall time of an
    older sweep.py's status.json, so that wall_s goes on adding up."""
    path = _log_path(d)
    lines = []
    if not os.path.exists(path):
        prev = None
        try:
            prev = read_json(os.path.join(d, "status.json")).get("wall_s")
        except (ToolError, AttributeError):
            pass
        if isinstance(prev, (int, float)):
            lines.append(f"earlier\t{prev:.3f}\tok\n")
    lines.append(f"{stage}\t{seconds:.3f}\t{status}\n")
    with open(path, "a") as f:
        f.write("".join(lines))


def wall_seconds(d):
    total = 0.0
    try:
        with open(_log_path(d)) as f:
            for line in f:
                parts = line.split("\t")
                if len(parts) >= 2:
                    try:
                        total += float(parts[1])
                    except ValueError:
                        pass
    except OSError:
        pass
    return total


def run_produce(d, p, tools):
    """Runs the producer (resuming from run.h5.ckpt when there). produce.finished, which no rule
    declares, outlives Snakemake's clean-up of a failed cluster job (it deletes every output of the
    point's group, produce.done too): a run.h5 that the same command finished is then kept, not
    simulated again."""
    files = pipeline.RunFiles(d, h5=os.path.join(d, "run.h5"))
    base = produce_command(tools, p, files.h5)
    finished = os.path.join(d, "produce.finished")
    stamp = os.path.join(d, "produce.done")
    key = json.dumps(p, sort_keys=True) + "\n"  # the point's parameters
    if os.path.exists(finished) and os.path.exists(files.h5) and not os.path.exists(files.h5 + ".ckpt"):
        with open(finished) as f:
            if f.read() == key:
                with open(stamp, "w") as g:
                    g.write(" ".join(base) + "  # run.h5 kept: finished before\n")
                return
    if os.path.exists(finished):
        os.remove(finished)
    cmd = list(base)
    if os.path.exists(files.h5):
        cmd.append("--resume" if os.path.exists(files.h5 + ".ckpt") else "--force")
    try:
        tools.run(timed(cmd, os.path.join(d, "produce.time")))
    except ToolError as e:
        why = str(e)
        if why.startswith("time: "):  # named after GNU time, which ran it
            why = why[len("time: "):]
        raise pipeline.StageError(f"produce: {why}") from None
    # A new trajectory invalidates whatever was derived from an older one.
    for stale in [files.trace, files.series, files.transitions, files.modulus] + \
            [files.fit(q) for q in pipeline.FIT_QUANTITIES]:
        if os.path.exists(stale):
            os.remove(stale)
    with open(finished, "w") as f:
        f.write(key)
    with open(stamp, "w") as f:
        f.write(" ".join(cmd) + "\n")


def run_stage(stage, d, tools, threads=1, quantity=None, drop_h5=False, point=None):
    files = pipeline.RunFiles(d, h5=os.path.join(d, "run.h5"))
    if stage == "init":
        try:
            params = json.loads(point or "")
            if not isinstance(params, dict):
                raise ValueError("not an object")
        except ValueError as e:
            raise pipeline.StageError(f"init: --point: not the point's parameters as JSON ({e})") from None
        os.makedirs(d, exist_ok=True)
        write_json(os.path.join(d, "point.json"), params)
    elif stage == "produce":
        run_produce(d, read_json(os.path.join(d, "point.json")), tools)
    elif stage == "trace":
        if os.path.exists(files.trace):
            os.remove(files.trace)
        pipeline.make_trace(files)
    elif stage == "series":
        if os.path.exists(files.series):
            os.remove(files.series)
        pipeline.make_series(files, tools, threads)
    elif stage == "transitions":
        pipeline.make_transitions(files, tools)
    elif stage == "fit":
        if quantity not in pipeline.FIT_QUANTITIES:
            raise pipeline.StageError(f"fit: unknown quantity {quantity!r}")
        pipeline.make_fit(files, tools, quantity)
    elif stage == "modulus":
        pipeline.make_modulus(files, tools)
    elif stage == "summary":
        need = [files.trace, files.series, files.transitions, files.modulus] + \
            [files.fit(q) for q in pipeline.FIT_QUANTITIES]
        missing = [os.path.basename(f) for f in need if not os.path.exists(f)]
        if missing:
            raise pipeline.StageError(f"summary: missing {', '.join(missing)}")
        if drop_h5 and os.path.exists(files.h5):
            try:
                os.remove(files.h5)
            except OSError as e:
                print(f"stage: cannot delete {files.h5}: {e.strerror}", file=sys.stderr)


def main(argv=None):
    ap = argparse.ArgumentParser(prog="stage.py", description="one stage of one sweep point (workflow/Snakefile)")
    ap.add_argument("stage", choices=STAGES)
    ap.add_argument("point_dir")
    ap.add_argument("--bin", required=True, help="directory of jamlines and jamlines-produce")
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--quantity", help="fit: the quantity (P, P_L, P_S, P_LL, P_SS, P_LS)")
    ap.add_argument("--drop-h5", action="store_true", help="summary: delete run.h5")
    ap.add_argument("--point", help="init: the content of point.json (JSON)")
    a = ap.parse_args(argv)
    d = a.point_dir
    name = os.path.basename(os.path.normpath(d)) + (f" {a.stage}" + (f" {a.quantity}" if a.quantity else ""))

    # SIGINT / SIGTERM (Ctrl-C, scancel, a time limit): passed on to the running tool (the producer
    # then writes its checkpoint), whose failure then ends this stage.
    def forward(signum, frame):
        RUNNING.interrupt_all()

    signal.signal(signal.SIGINT, forward)
    signal.signal(signal.SIGTERM, forward)
    t0 = time.monotonic()
    error = None
    try:
        tools = Tools(a.bin)
        why = tools.check(need_producer=a.stage == "produce") if a.stage not in ("init", "summary") else None
        if why:
            raise pipeline.StageError(f"{a.stage}: {why}")
        run_stage(a.stage, d, tools, a.threads, a.quantity, a.drop_h5, a.point)
    except pipeline.StageError as e:
        error = str(e)
    except ToolError as e:
        error = f"{a.stage}: {e}"
    except OSError as e:
        error = f"{a.stage}: {e.filename or d}: {e.strerror}"
    seconds = time.monotonic() - t0
    if a.stage == "init" and error is None:
        return 0
    try:
        log_stage(d, a.stage if not a.quantity else f"fit_{a.quantity}", seconds, "ok" if error is None else "failed")
        if error is not None or a.stage == "summary":
            write_json(os.path.join(d, "status.json"),
                       {"status": "ok" if error is None else "failed", "error": error, "wall_s": wall_seconds(d)})
    except OSError as e:
        print(f"stage.py: {d}: cannot record the status: {e.strerror}", file=sys.stderr)
    if error is not None:
        print(f"jamlines sweep: {name}: FAILED: {error}", file=sys.stderr)
        return 1
    return 0
