"""grid: the (delta, X_S, seed) grid of a sweep, the point directory names and parameters, and
the check that refuses a point directory made with other parameters. Shared by
scripts/sweep.py and workflow/Snakefile."""

import math
import os

from .tools import ToolError, read_json


class GridError(Exception):
    """A malformed grid value; str() names the option."""


def _items(value):
    """'0.1,0.2', [0.1, 0.2], 0.1 -> a list of strings."""
    if isinstance(value, (list, tuple)):
        out = []
        for v in value:
            out += _items(v)
        return out
    return [p.strip() for p in str(value).split(",") if p.strip()]


def float_list(value, flag, lo, hi, lo_open=False):
    out = []
    for part in _items(value):
        try:
            x = float(part)
        except ValueError:
            raise GridError(f"{flag}: '{part}' is not a number") from None
        if not math.isfinite(x) or x > hi or x < lo or (lo_open and x <= lo):
            raise GridError(f"{flag}: {part} is outside {'(' if lo_open else '['}{lo:g}, {hi:g}]")
        if x not in out:
            out.append(x)
    if not out:
        raise GridError(f"{flag}: no values")
    return out


def seed_list(value, flag="--seeds"):
    """'1', '1,2,5', '1-4' (inclusive range) or a list of these."""
    out = []
    for part in _items(value):
        try:
            if "-" in part[1:]:
                a, b = part.split("-", 1)
                vals = range(int(a), int(b) + 1)
                if not vals:
                    raise ValueError
            else:
                vals = [int(part)]
        except ValueError:
            raise GridError(f"{flag}: '{part}' is not a seed or a range A-B") from None
        for s in vals:
            if s < 0:
                raise GridError(f"{flag}: {s} is negative")
            if s not in out:
                out.append(s)
    if not out:
        raise GridError(f"{flag}: no values")
    return out


def point_name(delta, xs, seed):
    return f"delta{delta:g}_xs{xs:g}_seed{seed}"


def point_params(delta, xs, seed, n, time_scale, produce_args):
    """The content of point.json: what makes a point (the producer's inputs)."""
    return {"delta": delta, "x_s_requested": xs, "seed": seed, "n": n, "time_scale": time_scale,
            "produce_args": list(produce_args)}


def refusal(point_dir, want, hint="use another --out or delete that directory"):
    """None when point_dir/point.json is absent or holds `want`; else the one-line reason why
    the directory belongs to other parameters (it is then left untouched)."""
    pj = os.path.join(point_dir, "point.json")
    if not os.path.exists(pj):
        return None
    try:
        have = read_json(pj)
    except ToolError as e:
        return f"point: {e}"
    diff = [k for k in want if have.get(k) != want[k]]
    if not diff:
        return None
    k = diff[0]
    return f"point: {pj} was made with {k} = {have.get(k)!r}, this sweep asks {want[k]!r}: {hint}"


def check_scalars(n, time_scale, threads):
    if not isinstance(n, int) or n < 2:
        raise GridError(f"--n: {n} is below 2")
    if not (isinstance(time_scale, (int, float)) and time_scale > 0 and math.isfinite(time_scale)):
        raise GridError(f"--time-scale: {time_scale} must be a positive number")
    if not isinstance(threads, int) or threads < 1:
        raise GridError("--threads must be >= 1")
