"""diagram: the jamming diagram of a campaign, i.e. sweep points averaged over seeds.

points(dirs)      -> the usable points of one or more sweep directories (sweeprow values plus the
                     fit exponents behind K_L, K_S), and the points left out with the reason
aggregate(points) -> one row per (delta, X_S, N, transition): mean and standard error over seeds
summary(rows)     -> per (delta, N): the ends of the second line X_S* and X_S^o, the largest phi_J
                     and K on each line and where they lie, each with its grid and seed uncertainty

Conventions (scripts/README_scripts.md, "diagram.py"):
- seeds are the independent samples; sem = sd(ddof=1) / sqrt(n) over the seeds holding a value,
  NA with one seed (never 0);
- a transition-2 row exists where at least one seed found a second transition; its means are over
  those seeds, n_found says how many;
- X_S = 0 (no small particles) is the same run at every delta: such points are pooled by (N, seed),
  a seed run at several deltas is used once, and the pooled point is written under every delta;
- X_S = 1 is not shared: the small particles' damping (e_SS) and units (lengths, P and K scale
  with delta) depend on delta."""

import math
import os

import numpy as np

from . import pipeline, sweeprow
from .tools import ToolError, read_json

D = "dimensionless"
PU = sweeprow.PU
A = "2 r_L"

# Diagram quantity -> (sweep.tsv column template with {t} = 1 or 2 (None: not at that transition), unit,
# meaning). Transition 2 of `a` is NA: P does not start from zero at phi_J2 (the large particles
# already carry it), so P0 (phi - phi_J2)^a has no meaning for the total pressure.
QUANTITIES = [
    ("phi_J", ("phi_J_{t}", "phi_J_{t}"), D, "jamming density: peak of dn/dphi on the unloading branch (n_L: "
                                             "first transition, n_S: second)"),
    ("phi_tilde_J", ("phi_tilde_{t}", "phi_tilde_{t}"), D, "volume fraction of non-rattlers at phi_J"),
    ("phi_tilde_L", ("phi_tilde_L_{t}", "phi_tilde_L_{t}"), D, "large non-rattlers' volume fraction at phi_J"),
    ("phi_tilde_S", ("phi_tilde_S_{t}", "phi_tilde_S_{t}"), D, "small non-rattlers' volume fraction at phi_J"),
    ("Z_tilde", ("Z_tilde_{t}", "Z_tilde_{t}"), D, "contacts per non-rattler at phi_J"),
    ("Z_tilde_LL", ("Z_tilde_LL_{t}", "Z_tilde_LL_{t}"), D, "LL contacts per large non-rattler, eq. (4)"),
    ("Z_tilde_LS", ("Z_tilde_LS_{t}", "Z_tilde_LS_{t}"), D, "LS contacts per large non-rattler, eq. (5)"),
    ("Z_tilde_SS", ("Z_tilde_SS_{t}", "Z_tilde_SS_{t}"), D, "SS contacts per small non-rattler, eq. (6) (NA in a "
                                                           "seed without small non-rattlers: 0/0)"),
    ("Z_tilde_SL", ("Z_tilde_SL_{t}", "Z_tilde_SL_{t}"), D, "SL contacts per small non-rattler, eq. (7) (NA as "
                                                           "Z_tilde_SS)"),
    ("Z", ("Z_{t}", "Z_{t}"), D, "contacts per particle, rattlers included"),
    ("n_L", ("n_L_{t}", "n_L_{t}"), D, "fraction of large particles that are non-rattlers"),
    ("n_S", ("n_S_{t}", "n_S_{t}"), D, "fraction of small particles that are non-rattlers"),
    ("alpha_LL", ("alpha_LL_{t}", "alpha_LL_{t}"), A, "mean overlap of LL contacts"),
    ("alpha_LS", ("alpha_LS_{t}", "alpha_LS_{t}"), A, "mean overlap of LS contacts"),
    ("alpha_SS", ("alpha_SS_{t}", "alpha_SS_{t}"), A, "mean overlap of SS contacts"),
    ("a", ("a", None), D, "exponent of the fit P = P0 (phi - phi_J)^a of the total pressure above the first "
                          "transition (jamlines fit, plateau choice; Appendix C); NA at the second transition"),
    ("a_fit_K_L", ("a_fit_K_L_{t}", "a_fit_K_L_{t}"), D, "exponent of the fit of P_L that gives K_L here "
                                                         "(jamlines modulus; above the first transition)"),
    ("a_fit_K_S", ("a_fit_K_S_{t}", "a_fit_K_S_{t}"), D, "exponent of the fit of P_S that gives K_S here "
                                                         "(jamlines modulus; above this transition)"),
    ("phi_K", ("phi_K_{t}", "phi_K_{t}"), D, "where K is read: phi_J + 0.01"),
    ("K", ("K_{t}", "K_{t}"), PU, "bulk modulus K = K_L + K_S = phi dP/dphi at phi_J + 0.01 (from the species' "
                                  "power-law fits)"),
    ("K_L", ("K_L_{t}", "K_L_{t}"), PU, "large particles' part of K (0 where P_L is not jammed)"),
    ("K_S", ("K_S_{t}", "K_S_{t}"), PU, "small particles' part of K (0 where P_S is not jammed)"),
    ("K_LL", ("K_LL_{t}", "K_LL_{t}"), PU, "LL contacts' part of K"),
    ("K_SS", ("K_SS_{t}", "K_SS_{t}"), PU, "SS contacts' part of K"),
    ("K_LS", ("K_LS_{t}", "K_LS_{t}"), PU, "LS contacts' part of K (K = K_LL + K_SS + K_LS)"),
]
NAMES = [q[0] for q in QUANTITIES]
MONO_TOL = 1e-9
CRYSTAL = 0.5  # a seed whose crystal_L exceeds this on unloading has crystallised (n_crystallised)
EDGE = 0.005  # a transition this close to an end of the unloading branch is flagged (n_at_edge)


class DiagramError(Exception):
    """Inputs that cannot be averaged together (say, one point made with two protocols)."""


# --- points ---------------------------------------------------------------------------------

def _fit_exponents(modulus_path):
    """{(t, part): a} of the fits behind K_L and K_S in modulus.json (t = 1, 2)."""
    out = {}
    m = read_json(modulus_path)
    for tr in m.get("transitions", []):
        t = {"first": 1, "second": 2}.get(tr.get("transition"))
        for p in tr.get("parts", []):
            fit = p.get("fit") or {}
            if t and p.get("name") in ("K_L", "K_S") and fit.get("a") is not None:
                out[(t, p["name"])] = fit["a"]
    return out


def read_point(d):
    """One point directory -> dict of sweep.tsv values (None = NA) plus a_fit_K_L_t, a_fit_K_S_t,
    or raises ValueError with the reason it cannot be used."""
    if not os.path.exists(os.path.join(d, "status.json")):
        raise ValueError("no status.json (running, or never finished)")
    info = read_json(os.path.join(d, "point.json"))
    st = read_json(os.path.join(d, "status.json"))
    if st.get("status") != "ok":
        raise ValueError(f"status {st.get('status')}: {st.get('error')}")
    files = pipeline.RunFiles(d, h5=os.path.join(d, "run.h5"))
    for need in (files.transitions, files.series):
        if not os.path.exists(need):
            raise ValueError(f"no {os.path.basename(need)}")
    v = dict(zip([c[0] for c in sweeprow.columns()], sweeprow.row(d, files, dict(info, **st))))
    for t in (1, 2):
        for part in ("K_L", "K_S"):
            v[f"a_fit_{part}_{t}"] = None
    if os.path.exists(files.modulus):
        for (t, part), a in _fit_exponents(files.modulus).items():
            v[f"a_fit_{part}_{t}"] = a
    if v["phi_J_1"] is None:
        raise ValueError("transitions.json has no first transition")
    tr = read_json(files.transitions)
    br = tr.get("branch") or {}
    for t, key in ((1, "first"), (2, "second")):
        x = tr.get(key) or {}
        pj = x.get("phi_J")
        lo, hi = br.get("phi_min"), br.get("phi_max")
        v[f"at_edge_{t}"] = pj is not None and bool(
            (x.get("peak") or {}).get("at_edge") or (lo is not None and pj - lo < EDGE) or
            (hi is not None and hi - pj < EDGE))
    if v["N_L"] is None or v["delta"] is None or v["x_s_requested"] is None:
        raise ValueError("no delta, X_S or particle numbers")
    v["N"] = v["N_L"] + v["N_S"]
    if v.get("n") is not None and v["n"] != v["N"]:
        raise ValueError(f"point.json says n = {v['n']}, series.tsv holds {v['N']} particles")
    v["dir"] = os.path.abspath(d)
    v["produce_args"] = tuple(info.get("produce_args") or ())
    return v


def points(dirs):
    """Usable points of the sweep directories, and [(point dir, reason)] of those left out."""
    got, skipped = [], []
    for root in dirs:
        if not os.path.isdir(root):
            raise DiagramError(f"{root}: not a directory")
        for name in sorted(os.listdir(root)):
            d = os.path.join(root, name)
            if not os.path.exists(os.path.join(d, "point.json")):
                continue
            try:
                got.append(read_point(d))
            except (ValueError, ToolError, OSError, KeyError) as e:
                skipped.append((d, str(e)))
    return got, skipped


def is_mono_large(p):
    """No small particles: the same run at every delta (docs/conventions.md §1: X_S = 0)."""
    return p["N_S"] == 0 or p["x_s_requested"] <= MONO_TOL


def is_mono(p):
    return is_mono_large(p) or p["N_L"] == 0 or p["x_s_requested"] >= 1 - MONO_TOL


# --- statistics --------------------------------------------------------------------------------

def mean_sem(values):
    """(mean, sem, n) over the finite values; sem = sd(ddof=1)/sqrt(n), NA (nan) for n < 2."""
    v = np.array([x for x in values if x is not None and math.isfinite(x)], dtype=float)
    if v.size == 0:
        return math.nan, math.nan, 0
    if v.size == 1:
        return float(v[0]), math.nan, 1
    return float(v.mean()), float(v.std(ddof=1) / math.sqrt(v.size)), int(v.size)


def _protocol(p):
    return (p.get("time_scale"), p["produce_args"])


def group_points(pts):
    """{(delta, xs, N): [points]} with X_S = 0 points pooled under every delta of the same N.
    Returns (groups, notes, left_out) where left_out lists duplicate runs not used."""
    groups, left_out, notes = {}, [], []
    mono0 = {}
    deltas_by_n = {}
    for p in sorted(pts, key=lambda p: (p["delta"], p["x_s_requested"], p["seed"], p["dir"])):
        if is_mono_large(p):
            k = (p["N"], p["seed"])
            if k in mono0:
                left_out.append((p["dir"], f"same run as {mono0[k]['dir']} (X_S = 0: delta plays no role; "
                                           f"seed {p['seed']} used once)"))
                continue
            mono0[k] = p
            continue
        deltas_by_n.setdefault(p["N"], set()).add(p["delta"])
        groups.setdefault((p["delta"], p["x_s_requested"], p["N"]), []).append(p)
    for (n, seed), p in sorted(mono0.items()):
        ds = sorted(deltas_by_n.get(n, set())) or [p["delta"]]
        for d in ds:
            groups.setdefault((d, 0.0, n), []).append(dict(p, shared=True))
    if mono0:
        notes.append("X_S = 0 points (no small particles) are pooled by (N, seed) over the deltas they were run at "
                     "and written under every delta of the same N (mono_shared = 1)")
    out = {}
    for k, ps in groups.items():
        seen = {}
        keep = []
        for p in ps:
            if p["seed"] in seen:
                left_out.append((p["dir"], f"seed {p['seed']} of (delta, X_S, N) = {k} is also {seen[p['seed']]}"
                                           " (one used)"))
                continue
            seen[p["seed"]] = p["dir"]
            keep.append(p)
        protos = {_protocol(p) for p in keep}
        if len(protos) > 1:
            raise DiagramError(f"(delta, X_S, N) = {k}: points made with different protocols (time scale, producer "
                               f"options) cannot be averaged: " + ", ".join(
                                   f"{p['dir']}: {_protocol(p)}" for p in keep))
        out[k] = keep
    return out, notes, left_out


# --- the diagram table ---------------------------------------------------------------------------

def columns():
    c = [("delta", D, "size ratio r_S / r_L"),
         ("xs", D, "requested volume concentration of small particles X_S (the grid value)"),
         ("xs_realised", D, "realised X_S = N_S delta^3 / (N_L + N_S delta^3) (the same for every seed)"),
         ("N", "-", "number of particles N = N_L + N_S"),
         ("N_L", "-", "large particles"), ("N_S", "-", "small particles"),
         ("transition", "-", "1: first transition (n_L peak; both species when they jam together), 2: second "
                             "transition (a later n_S peak: small particles jamming onto the large ones' structure)"),
         ("n_seeds", "-", "seeds (runs) at this (delta, X_S, N) with status ok and transitions.json"),
         ("n_found", "-", "of these, seeds in which this transition was found (the means are over them)"),
         ("n_found_second", "-", "seeds at this point with a second transition (the same on both rows)"),
         ("seeds", "-", "the seeds at this point, comma-separated"),
         ("seeds_found", "-", "the seeds in which this transition was found"),
         ("n_at_edge", "-", f"of the n_found seeds, those whose phi_J lies within {EDGE} of an end of the unloading "
                            "branch (or whose dn/dphi peak is at its edge): the protocol's phi range may cut the "
                            "transition off, so treat such a value as suspect"),
         ("n_crystallised", "-", f"of the n_seeds, those whose large particles crystallised on the unloading "
                                 f"branch (crystal_L_max > {CRYSTAL}: series column crystal_L, Steinhardt Q6 over "
                                 "LL contacts); NA when the series predate the column"),
         ("mono_shared", "-", "1: an X_S = 0 point (no small particles) pooled over the deltas it was run at and "
                              "repeated under every delta"),
         ("time_scale", "-", "protocol duration factor of the runs (1 = the paper's T ~ 12000)")]
    for name, _, unit, meaning in QUANTITIES:
        c += [(f"{name}_mean", unit, f"{meaning}: mean over the seeds"),
              (f"{name}_sem", unit, "its standard error over seeds, sd(ddof=1)/sqrt(n) (NA with one seed)"),
              (f"{name}_n", "-", "seeds with a value")]
    return c


def _crystallised(ps):
    known = [p.get("crystal_L_max") for p in ps if p.get("crystal_L_max") is not None]
    return sum(1 for c in known if c > CRYSTAL) if known else None


def aggregate(groups):
    """Rows of diagram.tsv (lists in columns() order), sorted by N, delta, X_S, transition."""
    rows = []
    for (delta, xs, n) in sorted(groups, key=lambda k: (k[2], k[0], k[1])):
        ps = sorted(groups[(delta, xs, n)], key=lambda p: p["seed"])
        found = {1: [p for p in ps if p["phi_J_1"] is not None], 2: [p for p in ps if p["phi_J_2"] is not None]}
        for t in (1, 2):
            fp = found[t]
            if t == 2 and not fp:
                continue
            r = [delta, xs, ps[0]["x_s"], n, ps[0]["N_L"], ps[0]["N_S"], t, len(ps), len(fp), len(found[2]),
                 ",".join(str(p["seed"]) for p in ps), ",".join(str(p["seed"]) for p in fp) or None,
                 sum(1 for p in fp if p.get(f"at_edge_{t}")),
                 _crystallised(ps),
                 1 if any(p.get("shared") for p in ps) else 0, ps[0].get("time_scale")]
            for name, tmpl, _, _ in QUANTITIES:
                col = tmpl[t - 1]
                m, s, k = mean_sem([p.get(col.format(t=t)) for p in fp] if col else [])
                r += [m, s, k]
            rows.append(r)
    return rows


# --- the summary ---------------------------------------------------------------------------------

def summary_columns():
    return [("delta", D, "size ratio"), ("N", "-", "number of particles"),
            ("quantity", "-", "what is read (see how)"),
            ("value", "-", "the reading (unit of the quantity: X_S and phi dimensionless, K in " + PU + "); NA when "
                           "only a bound is known (see lo, hi)"),
            ("err_grid", "-", "uncertainty from the grid spacing (half the bracketing interval)"),
            ("err_seeds", "-", "uncertainty from the seed-to-seed spread (NA when not known: single seeds)"),
            ("lo", "-", "lower end of the interval the reading is known to lie in"),
            ("hi", "-", "upper end of that interval"),
            ("status", "-", "bracketed, bound (the line reaches the grid's end), edge (an extreme at the grid's "
                            "end), interior, none"),
            ("how", "-", "how the value was read")]


def _by_line(rows, cols, delta, n, t):
    idx = {c[0]: i for i, c in enumerate(cols)}
    sel = [r for r in rows if r[idx["delta"]] == delta and r[idx["N"]] == n and r[idx["transition"]] == t]
    return sorted(sel, key=lambda r: r[idx["xs"]]), idx


def _crossing(xa, fa, sa, xb, fb, sb, level=0.5):
    """X where f crosses level between (xa, fa) and (xb, fb) by linear interpolation, and its
    error from the seed errors sa, sb of f (nan when unknown)."""
    g = xb - xa
    x = xa + (level - fa) / (fb - fa) * g
    if not (math.isfinite(sa) and math.isfinite(sb)):
        return x, math.nan
    ds = g / (fb - fa) ** 2 * math.hypot((level - fb) * sa, (fa - level) * sb)
    return x, abs(ds)


def _fraction_sem(k, n):
    """sem of a 0/1 indicator found in k of n seeds (the mean_sem formula applied to it)."""
    if n < 2:
        return math.nan
    f = k / n
    return math.sqrt(f * (1 - f) / (n - 1))


def _line_ends(grid):
    """grid: [(xs, f, f_sem)] sorted, f = share of seeds with a second transition. The line is the
    points with f >= 1/2; returns the (x_o, x_star) readings as summary pieces."""
    on = [i for i, (_, f, _) in enumerate(grid) if f >= 0.5]
    if not on:
        none = (math.nan, math.nan, math.nan, math.nan, math.nan, "none",
                "no grid X_S where most seeds have a second transition")
        return none, none, ""
    i0, j0 = on[0], on[-1]
    gaps = [grid[i][0] for i in range(i0, j0 + 1) if grid[i][1] < 0.5]
    gap_note = (f"; inside the line X_S = {', '.join(f'{x:g}' for x in gaps)} has it in fewer than half the seeds"
                if gaps else "")
    xs = [g[0] for g in grid]
    if i0 == 0:
        x_o = (math.nan, math.nan, math.nan, 0.0, xs[0], "bound",
               f"the second line reaches the smallest X_S of the grid ({xs[0]:g}, found in "
               f"{grid[0][1]:.0%} of the seeds): X_S^o <= {xs[0]:g}; X_S = 0 has no small particles")
    else:
        a, b = grid[i0 - 1], grid[i0]
        x, es = _crossing(a[0], a[1], a[2], b[0], b[1], b[2])
        x_o = (x, (b[0] - a[0]) / 2, es, a[0], b[0], "bracketed",
               f"share of seeds with a second transition crosses 1/2 between X_S = {a[0]:g} ({a[1]:.0%}) and "
               f"{b[0]:g} ({b[1]:.0%}), linear interpolation")
    if j0 == len(grid) - 1:
        x_star = (math.nan, math.nan, math.nan, xs[-1], 1.0, "bound",
                  f"the second line reaches the largest X_S of the grid ({xs[-1]:g}, found in "
                  f"{grid[-1][1]:.0%} of the seeds): X_S* >= {xs[-1]:g}")
    else:
        a, b = grid[j0], grid[j0 + 1]
        x, es = _crossing(a[0], a[1], a[2], b[0], b[1], b[2])
        x_star = (x, (b[0] - a[0]) / 2, es, a[0], b[0], "bracketed",
                  f"share of seeds with a second transition falls through 1/2 between X_S = {a[0]:g} ({a[1]:.0%}) "
                  f"and {b[0]:g} ({b[1]:.0%}), linear interpolation: where the second line meets the first")
    return x_o, x_star, gap_note


def _n_s_crossing(pts):
    """pts: [(xs, n_S mean, sem)] of the first line: where n_S at the first transition first rises
    through 1/2 (the small particles join the first transition's network)."""
    pts = [p for p in pts if math.isfinite(p[1])]
    for a, b in zip(pts, pts[1:]):
        if a[1] < 0.5 <= b[1]:
            x, es = _crossing(*a, *b)
            return (x, (b[0] - a[0]) / 2, es, a[0], b[0], "bracketed",
                    f"n_S at the first transition rises through 1/2 between X_S = {a[0]:g} ({a[1]:.2f}) and "
                    f"{b[0]:g} ({b[1]:.2f}), linear interpolation of the seed means")
    if pts and pts[0][1] >= 0.5:
        return (math.nan, math.nan, math.nan, 0.0, pts[0][0], "bound",
                f"n_S >= 1/2 at the first transition from the smallest X_S of the grid ({pts[0][0]:g})")
    if pts:
        return (math.nan, math.nan, math.nan, pts[-1][0], 1.0, "bound",
                f"n_S < 1/2 at the first transition up to the largest X_S of the grid ({pts[-1][0]:g})")
    return (math.nan,) * 5 + ("none", "no first-transition points")


def _extreme(pts, what):
    """pts: [(xs, mean, sem)] -> (value piece, location piece) of the largest mean."""
    pts = [p for p in pts if math.isfinite(p[1])]
    if not pts:
        none = (math.nan,) * 5 + ("none", f"no {what} values")
        return none, none
    k = max(range(len(pts)), key=lambda i: pts[i][1])
    x, m, s = pts[k]
    lo = (pts[k - 1][0] + x) / 2 if k > 0 else x
    hi = (pts[k + 1][0] + x) / 2 if k < len(pts) - 1 else x
    s0 = s if math.isfinite(s) else 0.0
    cands = [p for p in pts if p[1] + (p[2] if math.isfinite(p[2]) else 0.0) >= m - s0]
    es = max(abs(p[0] - x) for p in cands) if (math.isfinite(s) or len(cands) > 1) else math.nan
    edge = len(pts) > 1 and k in (0, len(pts) - 1)
    status = "edge" if edge else ("interior" if len(pts) > 2 else "few points")
    tied = [p[0] for p in cands if p[0] != x]
    how = (f"largest seed mean of {what} over the {len(pts)} grid X_S of the line"
           + ("; at the grid's end, the maximum may lie beyond" if edge else "")
           + (f"; within one sem of it: X_S = {', '.join(f'{t:g}' for t in tied)}" if tied else ""))
    value = (m, math.nan, s, math.nan, math.nan, status, how)
    where = (x, (hi - lo) / 2, es, lo, hi, status,
             how + "; err_grid: half the distance to the neighbouring grid points, err_seeds: the farthest X_S whose "
                   "mean + sem reaches the largest mean - its sem")
    return value, where


def summary(rows):
    cols = columns()
    idx = {c[0]: i for i, c in enumerate(cols)}
    out = []
    keys = sorted({(r[idx["N"]], r[idx["delta"]]) for r in rows})
    for n, delta in keys:
        l1, _ = _by_line(rows, cols, delta, n, 1)
        l2, _ = _by_line(rows, cols, delta, n, 2)

        def trip(r, q):
            return (r[idx["xs"]], r[idx[q + "_mean"]], r[idx[q + "_sem"]])

        grid = [(r[idx["xs"]], r[idx["n_found_second"]] / r[idx["n_seeds"]],
                 _fraction_sem(r[idx["n_found_second"]], r[idx["n_seeds"]])) for r in l1]
        desc = "; ".join(f"X_S = {r[idx['xs']]:g}: {r[idx['n_seeds']]} seeds, {r[idx['n_found_second']]} with a "
                         "second transition" for r in l1)
        out.append([delta, n, "grid", len(l1), math.nan, math.nan, math.nan, math.nan, "-", desc])
        x_o, x_star, gap = _line_ends(grid)
        out.append([delta, n, "X_S_o", *x_o[:6], x_o[6] + gap])
        out.append([delta, n, "X_S_star", *x_star[:6], x_star[6] + gap])
        ns = _n_s_crossing([trip(r, "n_S") for r in l1])
        out.append([delta, n, "X_S_star_from_n_S", *ns])
        for t, line in ((1, l1), (2, l2)):
            for q, label in (("phi_J", "phi_J"), ("K", "K")):
                v, w = _extreme([trip(r, q) for r in line], f"{label} on line {t}")
                out.append([delta, n, f"{label}_max_{t}", *v])
                out.append([delta, n, f"x_s_at_{label}_max_{t}", *w])
    return out
