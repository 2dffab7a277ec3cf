"""pipeline: the derived files of one run, each made once and kept (a stage whose output exists
is skipped, so an interrupted sweep resumes where it stopped):

    run.h5 --(h5py)--------------------------> trace.tsv        (fine trace, Fig. 2)
    run.h5 --jamlines series-----------------> series.tsv
    series.tsv --jamlines transitions --json-> transitions.json
    series.tsv --jamlines fit --quantity Q --> fit_Q.json       (Q = P, P_L, P_S, P_LL, P_SS, P_LS)
    series.tsv --jamlines modulus --curve ---> modulus.json

A fit of a part that does not exist (P_S without small particles) is recorded as
{"status": "absent"}; a fit whose scan has no acceptable choice (exit status 2) keeps the
tool's JSON, whose "chosen" is null."""

import os

import numpy as np

from .tables import write_table
from .tools import ToolError, write_json

FIT_QUANTITIES = ("P", "P_L", "P_S", "P_LL", "P_SS", "P_LS")

TRACE_UNITS = {
    "volume_fraction": ("dimensionless", "volume fraction phi"),
    "kinetic_energy": ("kappa_n (2 r_L)^2", "kinetic energy E_kin"),
    "potential_energy": ("kappa_n (2 r_L)^2", "elastic energy E_pot"),
    "pressure": ("kappa_n / (2 r_L)", "static (elastic) pressure"),
    "pressure_damping": ("kappa_n / (2 r_L)", "dashpot part of the pressure"),
    "phase": ("-", "protocol phase code (0 initial, 1 compression, 2 relaxation, 3 loading, 4 unloading)"),
    "contacts": ("-", "number of contacts"),
}


class StageError(Exception):
    """A stage failed; str() is 'stage: one-line reason'."""


def _write_text(path, text):
    tmp = f"{path}.tmp{os.getpid()}"
    with open(tmp, "w", encoding="utf-8") as f:
        f.write(text)
    os.replace(tmp, path)


def extract_trace(h5_path, out_path):
    """Writes the fine trace /jamlines/trace of a jamlines H5MD file as a commented TSV."""
    import h5py  # only this stage needs h5py

    try:
        with h5py.File(h5_path, "r") as f:
            if "jamlines/trace" not in f:
                raise StageError(f"trace: {h5_path}: no /jamlines/trace group (not written by jamlines-produce?)")
            g = f["jamlines/trace"]
            names = sorted(k for k in g.keys() if "value" in g[k])
            if not names:
                raise StageError(f"trace: {h5_path}: /jamlines/trace holds no value datasets")
            first = g[names[0]]
            if "step" not in first or "time" not in first:
                raise StageError(f"trace: {h5_path}: /jamlines/trace/{names[0]} lacks step/time")
            step = np.asarray(first["step"][()], dtype=np.int64)
            time = np.asarray(first["time"][()], dtype=float)
            values = {k: np.asarray(g[k]["value"][()], dtype=float) for k in names}
            # formats/SCHEMA.md: a sample counts once its value, step and time all exist (step
            # and time are written last), so the shortest of them is the trace's length.
            n = min([step.shape[0], time.shape[0]] + [v.shape[0] for v in values.values()])
            step, time = step[:n], time[:n]
            values = {k: v[:n] for k, v in values.items()}
    except OSError as e:
        raise StageError(f"trace: {h5_path}: cannot read as HDF5 ({e})") from None
    cols = [("step", "-", "simulation step"), ("time", "t_u", "simulation time")]
    for k in names:
        unit, meaning = TRACE_UNITS.get(k, ("file unit", k))
        cols.append((k, unit, meaning))
    rows = [[int(step[i]), time[i]] + [values[k][i] for k in names] for i in range(step.shape[0])]
    write_table(out_path, f"fine trace of {os.path.basename(h5_path)} (/jamlines/trace)", cols, rows,
                notes=[f"source: {os.path.abspath(h5_path)}"])


class RunFiles:
    """The derived files of one run in one directory."""

    def __init__(self, out_dir, h5=None, series=None):
        self.dir = out_dir
        self.h5 = h5
        self.series = series or os.path.join(out_dir, "series.tsv")
        self.trace = os.path.join(out_dir, "trace.tsv")
        self.transitions = os.path.join(out_dir, "transitions.json")
        self.modulus = os.path.join(out_dir, "modulus.json")
        self.fit_paths = {}  # quantity -> an existing fit JSON elsewhere (figures.py's inputs)

    def fit(self, q):
        return self.fit_paths.get(q) or os.path.join(self.dir, f"fit_{q}.json")


def make_trace(files):
    if os.path.exists(files.trace):
        return False
    if not files.h5 or not os.path.exists(files.h5):
        raise StageError(f"trace: no run.h5 to read the trace from in {files.dir}")
    extract_trace(files.h5, files.trace)
    return True


def make_series(files, tools, threads=1):
    if os.path.exists(files.series):
        return False
    if not files.h5 or not os.path.exists(files.h5):
        raise StageError(f"series: no trajectory to analyse for {files.series}")
    try:
        tools.run([tools.jamlines, "series", files.h5, "-o", files.series, "--threads", str(threads), "-q"])
    except ToolError as e:
        raise StageError(f"series: {e}") from None
    return True


def make_transitions(files, tools):
    if os.path.exists(files.transitions):
        return False
    try:
        _, out = tools.run([tools.jamlines, "transitions", files.series, "--json"])
    except ToolError as e:
        raise StageError(f"transitions: {e}") from None
    _write_text(files.transitions, out)
    return True


def make_fit(files, tools, q):
    path = files.fit(q)
    if os.path.exists(path):
        return False
    try:
        # Exit status 2: the scan found no acceptable fit; its JSON (chosen = null) is kept.
        _, out = tools.run([tools.jamlines, "fit", files.series, "--quantity", q, "--json"], ok_codes=(0, 2))
    except ToolError as e:
        if "is NA on every frame" in str(e):
            write_json(path, {"quantity": q, "status": "absent", "message": str(e)})
            return True
        raise StageError(f"fit {q}: {e}") from None
    _write_text(path, out)
    return True


def make_modulus(files, tools):
    if os.path.exists(files.modulus):
        return False
    try:
        _, out = tools.run([tools.jamlines, "modulus", files.series, "--json", "--curve"])
    except ToolError as e:
        raise StageError(f"modulus: {e}") from None
    _write_text(files.modulus, out)
    return True


def analyse(files, tools, threads=1, need_trace=True):
    """Every analysis stage after the producer; returns the number of stages that ran."""
    ran = 0
    if need_trace:
        ran += make_trace(files)
    ran += make_series(files, tools, threads)
    ran += make_transitions(files, tools)
    for q in FIT_QUANTITIES:
        ran += make_fit(files, tools, q)
    ran += make_modulus(files, tools)
    return ran
