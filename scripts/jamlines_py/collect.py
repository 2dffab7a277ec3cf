"""collect: OUT/sweep.tsv, one row per point directory (sweeprow.py's columns), from the
point directories' files. Used by workflow/Snakefile (rule sweep_tsv, and on error) and by
`scripts/sweep.py --collect-only`."""

import os
import sys

from . import pipeline, sweeprow
from .tables import write_table
from .tools import ToolError, read_json


def point_dirs(out_dir):
    """Every point directory (one holding point.json) of a sweep directory."""
    return sorted(n for n in os.listdir(out_dir) if os.path.exists(os.path.join(out_dir, n, "point.json")))


def collect(out_dir, names=None, refused=None, prog="sweep"):
    """Writes OUT/sweep.tsv from the point directories (all of them when names is None); points
    in `refused` (name -> error) are listed as failed with that error. Returns (path, rows)."""
    refused = refused or {}
    if names is None:
        names = point_dirs(out_dir)
    rows = []
    for n in names:
        d = os.path.join(out_dir, n)
        try:
            info = read_json(os.path.join(d, "point.json"))
        except ToolError as e:
            if n in refused:  # a refused point whose point.json is unreadable still gets its row
                info = {}
            else:
                print(f"{prog}: skipping {d}: {e}", file=sys.stderr)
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
    write_table(path, "jamlines sweep: one row per (delta, X_S, seed) point (workflow/Snakefile, scripts/sweep.py)",
                cols, rows,
                notes=["transitions on the unloading branch; quantities at a transition from the jammed side "
                       "(jamlines transitions); fits P = P0 (phi - phi_J)^a above the first transition "
                       "(jamlines fit, plateau choice); K at phi_J + 0.01 (jamlines modulus)",
                       "suffix _1 / _2: first / second transition; NA: no such value (e.g. no second transition)"])
    return path, rows
