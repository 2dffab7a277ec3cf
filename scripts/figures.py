#!/usr/bin/python3
"""figures.py: the figures of Petit et al. (Figs. 1-17, appendices included) as PNG plus the TSV
of exactly the data plotted, from single runs and/or a sweep made by sweep.py.

Runs under /usr/bin/python3 (Debian's numpy, matplotlib and h5py; a `python3` earlier on PATH
may lack them). Matplotlib's Agg backend: no display needed.

    figures.py --run sweep/delta0.41_xs0.1_seed1 --run my_run/ --sweep sweep/ --out figures/

--run takes a sweep point, a directory with run.h5 and/or series.tsv, or such a file itself;
what a run lacks (trace, transitions, fits, moduli) is computed once with the jamlines tools
into OUT/derived/. Figures of single runs (2, 3, 4, 10, 11, 14-17) use the --run inputs, or a
few sweep points when no --run is given; figures across X_S (5-9, 12) need --sweep and are
skipped with a note otherwise; --diagram (diagram.tsv of diagram.py) draws them, and diagram
versions of Figs. 11 and 14, from seed means with standard-error bars. Figs. 1 and 13 are closed forms. Each figure is written as
OUT/figNN_name.png and OUT/figNN_name.tsv; OUT/figures.txt lists what was made or skipped.
Exit status: 0 when every figure was made or skipped for want of input, 1 when one failed,
2 for a usage error.
"""

import argparse
import math
import os
import sys
import traceback

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import matplotlib.ticker  # noqa: E402,F401
import numpy as np  # noqa: E402

from jamlines_py.runs import Missing, Run  # noqa: E402
from jamlines_py.tables import TableError, read_table, write_table  # noqa: E402
from jamlines_py.tools import ToolError, Tools, default_bin_dir  # noqa: E402

PROG = "figures.py"
D = "dimensionless"
PU = "kappa_n/(2 r_L)"
PU_TEX = r"[$\kappa_n/2r_L$]"
PHI_RCP, PHI_RCP_TILDE, K_MONO, A_MONO, Z_ISO = 0.64, 0.61, 0.76, 1.25, 6.0
MAX_PANELS = 9     # runs in one panel figure
MAX_COLUMNS = 4    # runs in a figure with one column per run (Figs. 14-16)
SCAN_SCALE_FROM = 8  # Figs. 15-16: fits of at least this many points set the vertical ranges
DELTA_SPLIT = 0.3  # Fig. 15 (paper: delta = 0.41) holds runs with delta >= this, Fig. 16 (0.15) the others

plt.rcParams.update({"font.size": 8.5, "axes.titlesize": 8.5, "legend.fontsize": 7.5, "figure.dpi": 110,
                     "savefig.dpi": 130, "axes.grid": True, "grid.alpha": 0.25, "lines.linewidth": 1.2})
C_L, C_S, C_LS, C_P = "tab:blue", "tab:red", "tab:purple", "k"
TYPE_COLOR = {"LL": C_L, "SS": C_S, "LS": C_LS}


class Skip(Exception):
    """A figure cannot be made from the given inputs (not an error)."""


# --- small helpers ------------------------------------------------------------------------

def finite(x):
    return x is not None and isinstance(x, (int, float, np.floating)) and math.isfinite(x)


def nan_if_none(v):
    return np.array([np.nan if x is None else float(x) for x in v], dtype=float)


def grid(n, w=3.3, h=2.5, max_cols=None):
    """n panels: per-run figures in up to 2 columns (3 above four panels); max_cols overrides."""
    ncols = max_cols if max_cols else (1 if n == 1 else (2 if n <= 4 else 3))
    ncols = min(ncols, n)
    nrows = math.ceil(n / ncols)
    fig, axes = plt.subplots(nrows, ncols, figsize=(w * ncols + 0.3, h * nrows + 0.3), squeeze=False,
                             layout="constrained")
    flat = axes.ravel()
    for ax in flat[n:]:
        ax.set_visible(False)
    return fig, flat[:n]


def panel_letter(ax, k, text=""):
    ax.set_title(f"({chr(ord('a') + k)}) {text}".strip(), loc="left")


def mark_transitions(ax, run):
    """Triangles pointing down at phi_J along the top edge: open = first transition, solid = second
    (the paper's open and solid symbols)."""
    trans = matplotlib.transforms.blended_transform_factory(ax.transData, ax.transAxes)
    for which, face in (("first", "white"), ("second", "k")):
        pj = run.phi_j(which)
        if finite(pj):
            ax.plot([pj], [0.985], ls="", marker="v", ms=7, mfc=face, mec="k", mew=0.9, transform=trans,
                    clip_on=False, zorder=5, label=f"$\\phi_J$, {which} transition")
            ax.axvline(pj, color="0.5", lw=0.5, ls=":", zorder=0)


def figure_legend(fig, axes, extra=(), ncol=None):
    """One legend below the panels, with every distinct label of the axes (plus extra handles)."""
    seen, hs, ls = set(), [], []
    for ax in axes:
        for h, l in zip(*ax.get_legend_handles_labels()):
            if l not in seen and not l.startswith("_"):
                seen.add(l)
                hs.append(h)
                ls.append(l)
    for h, l in extra:
        if l not in seen:
            seen.add(l)
            hs.append(h)
            ls.append(l)
    if hs:
        fig.legend(hs, ls, loc="upper center", bbox_to_anchor=(0.5, 0.0), ncol=ncol or min(4, len(hs)),
                   frameon=False)


def delta_styles(deltas):
    markers = ["o", "s", "^", "D", "v", "P", "X", "<", ">"]
    cmap = plt.get_cmap("tab10")
    return {d: (cmap(i % 10), markers[i % len(markers)]) for i, d in enumerate(sorted(deltas))}


def log_minor_labels(ax):
    """Label minor ticks too on a log axis spanning about a decade (else it shows one label)."""
    lo, hi = ax.get_ylim()
    if lo > 0 and hi / lo < 300:
        ax.yaxis.set_minor_formatter(matplotlib.ticker.LogFormatterSciNotation(labelOnlyBase=False,
                                                                               minor_thresholds=(3, 1)))
        ax.tick_params(axis="y", which="minor", labelsize=6.5)


TRANSITION_KEYS = [(plt.Line2D([], [], ls="", marker="o", mfc="white", mec="0.3"), "first transition (open)"),
                   (plt.Line2D([], [], ls="", marker="o", mfc="0.3", mec="0.3"), "second transition (solid)")]


class Figures:
    def __init__(self, args, tools):
        self.args = args
        self.out = args.out
        self.tools = tools
        self.log = []  # (figure, status, note)
        self.runs = []
        self.run_notes = []
        self.sweep = None
        self.sweep_rows = None
        self.diagram = None  # diagram.tsv (scripts/diagram.py): sweep figures from it, mean +- sem

    # --- output ---------------------------------------------------------------------------
    def save(self, fig, stem, title, columns, rows, notes=()):
        png = os.path.join(self.out, stem + ".png")
        tsv = os.path.join(self.out, stem + ".tsv")
        # The table first: a figure whose table cannot be written is not saved either.
        write_table(tsv, f"{stem}: {title}", columns, rows, notes=list(notes), digits=self.args.digits)
        fig.savefig(png, bbox_inches="tight", dpi=self.args.dpi)
        plt.close(fig)
        return png

    def note(self, stem, status, text):
        self.log.append((stem, status, text))
        stream = sys.stderr
        print(f"{PROG}: {stem}: {status}{': ' + text if text else ''}", file=stream)

    # --- inputs ---------------------------------------------------------------------------
    def load_inputs(self):
        cache = os.path.join(self.out, "derived")
        self.bad_inputs = 0
        for src in self.args.run:
            try:
                r = Run(src, self.tools, cache, threads=self.args.threads)
                r.series  # fail early on an unreadable run
                self.runs.append(r)
            except Missing as e:
                self.bad_inputs += 1
                self.run_notes.append(f"error: --run {src}: {e} (left out)")
        if self.args.sweep:
            path = self.args.sweep
            if os.path.isdir(path):
                path = os.path.join(path, "sweep.tsv")
            try:
                self.sweep = read_table(path)
                self.sweep_path = path
                self.sweep_dir = os.path.dirname(os.path.abspath(path))
            except TableError as e:
                raise SystemExit(f"{PROG}: error: --sweep: {e}")
            for c in ("status", "delta", "x_s", "x_s_requested", "phi_J_1"):
                if not self.sweep.has(c):
                    raise SystemExit(f"{PROG}: error: --sweep: {path}: no column '{c}' (not a sweep.py table?)")
            ok = [i for i, s in enumerate(self.sweep["status"]) if s == "ok"]
            if not ok:
                self.run_notes.append(f"--sweep {path}: no point with status ok")
            self.sweep_rows = ok
            if not self.runs and ok:
                self.runs = self.pick_sweep_points(ok)
        if self.args.diagram:
            try:
                self.diagram = read_table(self.args.diagram)
            except TableError as e:
                raise SystemExit(f"{PROG}: error: --diagram: {e}")
            for c in ("delta", "xs", "xs_realised", "N", "transition", "n_seeds", "n_found", "phi_J_mean",
                      "phi_J_sem", "K_mean"):
                if not self.diagram.has(c):
                    raise SystemExit(f"{PROG}: error: --diagram: {self.args.diagram}: no column '{c}' (not a "
                                     "diagram.py table?)")
            if self.sweep is not None:
                self.run_notes.append("--diagram given: the figures across X_S use it, not --sweep")
        for n in self.run_notes:
            print(f"{PROG}: {n}", file=sys.stderr)

    def pick_sweep_points(self, ok):
        """Without --run: the points at the smallest and largest delta and X_S (the paper's four
        cases are delta 0.15, 0.41 x X_S 0.1, 0.4), first seed."""
        t = self.sweep
        ds = sorted({t["delta"][i] for i in ok})
        xs = sorted({t["x_s_requested"][i] for i in ok})
        want = [(d, x) for d in sorted({ds[0], ds[-1]}) for x in sorted({xs[0], xs[-1]})]
        picked = []
        for d, x in want:
            cand = [i for i in ok if t["delta"][i] == d and t["x_s_requested"][i] == x]
            if cand:
                i = min(cand, key=lambda k: t["seed"][k])
                try:
                    r = Run(os.path.join(self.sweep_dir, t["point"][i]), self.tools,
                            os.path.join(self.out, "derived"), threads=self.args.threads)
                    r.series
                    picked.append(r)
                except Missing as e:
                    self.run_notes.append(f"sweep point {t['point'][i]} ignored: {e}")
        if picked:
            self.run_notes.append("no --run given: single-run figures use the sweep points " +
                                  ", ".join(r.name for r in picked))
        return picked

    def usable(self, stem, need):
        """Runs that have what `need(run)` asks for; the others are noted."""
        out = []
        for r in self.runs:
            try:
                need(r)
                out.append(r)
            except Missing as e:
                self.note(stem, "note", f"run left out: {e}")
        if not out:
            raise Skip("no --run input has the data" if self.runs else "no --run input (and no sweep point)")
        if len(out) > MAX_PANELS:
            self.note(stem, "note", f"{len(out)} runs: only the first {MAX_PANELS} are drawn")
            out = out[:MAX_PANELS]
        return out

    # --- sweep aggregation ------------------------------------------------------------------
    def sweep_groups(self, quantities):
        """Per (delta, requested X_S): mean realised X_S and mean, standard deviation (key q_err),
        count of each quantity over the points (seeds) with status ok. From --diagram when given."""
        if self.diagram is not None:
            return self.diagram_groups(quantities)
        if self.sweep is None:
            raise Skip("needs --sweep or --diagram")
        if not self.sweep_rows:
            raise Skip("the sweep has no point with status ok")
        t = self.sweep
        for q in quantities:
            if not t.has(q):
                raise Skip(f"sweep.tsv has no column {q} (made by an older sweep.py? run sweep.py --collect-only)")
        keys = sorted({(t["delta"][i], t["x_s_requested"][i]) for i in self.sweep_rows})
        groups = []
        for d, x in keys:
            rows = [i for i in self.sweep_rows if t["delta"][i] == d and t["x_s_requested"][i] == x]
            g = {"delta": d, "key": d, "label": f"δ = {d:g}", "x_s": float(np.nanmean([t["x_s"][i] for i in rows])),
                 "n_points": len(rows)}
            for q in quantities:
                v = np.array([t[q][i] for i in rows], dtype=float)
                v = v[np.isfinite(v)]
                g[q] = float(v.mean()) if v.size else math.nan
                g[q + "_err"] = float(v.std(ddof=1)) if v.size > 1 else math.nan
                g[q + "_count"] = int(v.size)
            groups.append(g)
        return groups

    # sweep.tsv column (suffix _1 / _2 = transition) -> diagram.tsv quantity, where they differ
    DIAGRAM_NAMES = {"phi_tilde": "phi_tilde_J"}

    def diagram_groups(self, quantities):
        """The groups of sweep_groups from diagram.tsv: per (delta, X_S, N) the seed mean of each
        quantity (sweep.tsv names, e.g. phi_J_2), its standard error over seeds (q_err) and the number
        of seeds with a value (q_count)."""
        t = self.diagram
        idx = {}
        for i in range(len(t)):
            idx.setdefault((t["delta"][i], t["xs"][i], t["N"][i]), {})[int(t["transition"][i])] = i
        multi_n = len({k[2] for k in idx}) > 1
        groups = []
        for (d, x, n), rows in sorted(idx.items(), key=lambda kv: (kv[0][2], kv[0][0], kv[0][1])):
            first = rows.get(1, next(iter(rows.values())))
            g = {"delta": d, "N": int(n), "key": (d, int(n)), "x_s": t["xs_realised"][first], "xs": x,
                 "n_points": int(t["n_seeds"][first]),
                 "label": f"δ = {d:g}" + (f", N = {int(n)}" if multi_n else "")}
            for q in quantities:
                base, _, tr = q.rpartition("_")
                if tr not in ("1", "2"):
                    base, tr = q, "1"
                name = self.DIAGRAM_NAMES.get(base, base)
                if not t.has(name + "_mean"):
                    raise Skip(f"{self.args.diagram} has no column {name}_mean (made by an older diagram.py?)")
                i = rows.get(int(tr))
                g[q] = t[name + "_mean"][i] if i is not None else math.nan
                g[q + "_err"] = t[name + "_sem"][i] if i is not None else math.nan
                g[q + "_count"] = int(t[name + "_n"][i]) if i is not None and t.has(name + "_n") else 0
            groups.append(g)
        if not groups:
            raise Skip(f"{self.args.diagram}: no rows")
        return groups

    def furnas(self, phi_rcp):
        if self.tools.check(need_producer=False):
            raise Skip(self.tools.check(need_producer=False))
        _, d = self.tools.json([self.tools.jamlines, "model", "furnas", "--json", "--phi-rcp", repr(phi_rcp),
                                "--points", "401"])
        rows = d["rows"]
        return (np.array([r["X_S"] for r in rows]), nan_if_none([r["phi"] for r in rows]), d)

    def sweep_scatter(self, ax, groups, q1, q2, styles, err=None):
        """Open symbols: q1 (first transition); solid: q2 (second). Error bars: seed spread when
        there are several seeds, else the given error column."""
        for key in sorted({g["key"] for g in groups}):
            gs = sorted([g for g in groups if g["key"] == key], key=lambda g: g["x_s"])
            col, mk = styles[key]
            x = np.array([g["x_s"] for g in gs])
            for q, filled in ((q1, False), (q2, True)):
                if q is None:
                    continue
                y = np.array([g[q] for g in gs])
                e = np.array([g[q + "_err"] for g in gs])
                if err and np.all(~np.isfinite(e)):
                    e = np.array([g.get(err[q], math.nan) if err.get(q) else math.nan for g in gs])
                m = np.isfinite(y)
                if not m.any():
                    continue
                ax.errorbar(x[m], y[m], yerr=np.where(np.isfinite(e[m]), e[m], 0.0), ls="-" if not filled else ":",
                            lw=0.8, color=col, marker=mk, ms=5, mfc=col if filled else "white", mec=col, capsize=2,
                            label=gs[0]["label"] if not filled else None)

    # =========================================================================================
    # Fig. 1: N_L, N_S against X_S (docs/conventions.md §1, the producer's rounding)
    def fig01(self):
        stem = "fig01_particle_numbers"
        n = self.args.scene_n
        deltas = sorted({float(x) for x in self.args.scene_deltas.split(",")})
        xs = np.round(np.linspace(0.0, 1.0, 501), 10)
        fig, ax = plt.subplots(figsize=(4.2, 3.2), layout="constrained")
        styles = delta_styles(deltas)
        rows = []
        for d in deltas:
            d3 = d ** 3
            # As producer/scene.cpp: N_L = llround(N (1 - X_S) d^3 / ((1 - X_S) d^3 + X_S)).
            nl = np.floor(n * (1 - xs) * d3 / ((1 - xs) * d3 + xs) + 0.5).astype(int)
            ns = n - nl
            real = ns * d3 / (nl + ns * d3)
            col, mk = styles[d]
            ax.plot(xs, nl, "-", color=col, label=f"$N_L$, δ = {d:g}")
            ax.plot(xs, ns, "--", color=col, label=f"$N_S$, δ = {d:g}")
            rows += [[d, xs[i], real[i], int(nl[i]), int(ns[i])] for i in range(xs.size)]
        ax.set_yscale("log")  # N_L falls to a few particles at small delta
        ax.set_ylim(0.8, n * 1.6)
        ax.set_xlabel("$X_S$ (requested)")
        ax.set_ylabel("number of particles")
        ax.set_title(f"$N = N_L + N_S$ = {n} (log scale; 0 not shown)")
        figure_legend(fig, [ax], ncol=len(deltas))
        self.save(fig, stem, "numbers of large and small particles against X_S", [
            ("delta", D, "size ratio r_S / r_L"), ("x_s_requested", D, "requested X_S"),
            ("x_s", D, "realised X_S = N_S delta^3 / (N_L + N_S delta^3)"), ("N_L", "-", "large particles"),
            ("N_S", "-", "small particles")], rows,
            notes=[f"N = {n}; N_L rounded to the nearest integer as jamlines-produce does (docs/conventions.md §1)",
                   "the paper's inset (3D pictures of packings at phi_max) is not drawn"])

    # Fig. 2: phi(t) and E_kin/E_pot(t) from the fine trace, arrows at the transitions
    def fig02(self):
        stem = "fig02_protocol"
        runs = self.usable(stem, lambda r: r.trace)
        fig, (a1, a2) = plt.subplots(2, 1, figsize=(5.4, 5.2), sharex=True, layout="constrained")
        rows = []
        cmap = plt.get_cmap("tab10")
        maxp = self.args.max_trace_points
        phase_names = {0: "initial", 1: "compression", 2: "relaxation", 3: "loading", 4: "unloading"}
        strides, phases = [], []
        for k, r in enumerate(runs):
            t = r.trace
            time, phi = t["time"], t["volume_fraction"]
            ek, ep = t["kinetic_energy"], t["potential_energy"]
            stride = max(1, math.ceil(time.size / maxp)) if maxp > 0 else 1
            strides.append(stride)
            sel = np.arange(0, time.size, stride)
            ratio = np.where(ep > 0, ek / np.where(ep > 0, ep, 1.0), np.nan)
            col = cmap(k % 10)
            a1.plot(time[sel], phi[sel], color=col, label=r.label)
            a2.plot(time[sel], ratio[sel], color=col, lw=0.8)
            for i in sel:
                rows.append([r.key(), "trace", time[i], phi[i], ek[i], ep[i], ratio[i]])
            if t.has("phase"):
                ph = t["phase"]
                cuts = [0] + list(np.nonzero(np.diff(ph) != 0)[0] + 1) + [ph.size - 1]
                phases.append([(float(time[i]), int(ph[i])) for i in cuts])
            try:
                tr = r.transitions
            except Missing as e:
                self.note(stem, "note", f"no arrows for {r.name}: {e}")
                continue
            ok = np.isfinite(ratio) & (ratio > 0)
            for which, face in (("first", "white"), ("second", col)):
                x = tr.get(which)
                if not x or not finite(x.get("time")):
                    continue
                tt = x["time"]
                y = float(np.exp(np.interp(tt, time[ok], np.log(ratio[ok])))) if ok.any() else math.nan
                if finite(y):
                    # A triangle just above the curve, pointing down at it (the paper's arrows).
                    a2.plot([tt], [y * 3.0], ls="", marker="v", ms=8, mfc=face, mec=col, mew=1.2, zorder=5)
                rows.append([r.key(), f"{which}_transition", tt, x.get("phi_J"), math.nan, math.nan, y])
        # Phase boundaries, when every run has the same ones (same protocol and time scale).
        # (within half a percent of the run time: trace samples fall on different steps when dt differs)
        tol = 0.005 * max((p[-1][0] - p[0][0] for p in phases), default=0.0)
        if phases and len(phases) == len(runs) and all(
                len(p) == len(phases[0]) and all(abs(a[0] - b[0]) <= tol and a[1] == b[1]
                                                 for a, b in zip(p, phases[0])) for p in phases):
            p = phases[0]
            span = p[-1][0] - p[0][0]
            for (t0, code), (t1, _) in zip(p[:-1], p[1:]):
                if t0 > p[0][0]:
                    a1.axvline(t0, color="0.6", lw=0.6, ls=":")
                if t1 - t0 > 0.02 * span:
                    a1.text(t0 + 0.004 * span, 0.97, phase_names.get(code, "?"), rotation=90,
                            transform=a1.get_xaxis_transform(), fontsize=6.5, color="0.35", ha="left", va="top")
        elif phases:
            self.note(stem, "note", "runs with different protocol times: phase boundaries not drawn")
        a2.set_yscale("log")
        a1.set_ylabel(r"$\phi$")
        a2.set_ylabel(r"$E_{\rm kin}/E_{\rm pot}$")
        a2.set_xlabel(r"$t$ [$t_u$]")
        figure_legend(fig, [a1], extra=[
            (plt.Line2D([], [], ls="", marker="v", ms=8, mfc="white", mec="k"), "first transition (unloading)"),
            (plt.Line2D([], [], ls="", marker="v", ms=8, mfc="k", mec="k"), "second transition")], ncol=2)
        panel_letter(a1, 0, "volume fraction")
        panel_letter(a2, 1, "energy ratio (log scale)")
        self.save(fig, stem, "phi and E_kin/E_pot against time, arrows at the transitions (unloading)", [
            ("run", "-", "run name"), ("kind", "-", "trace sample, or first/second_transition (an arrow)"),
            ("time", "t_u", "simulation time"), ("phi", D, "volume fraction (phi_J for an arrow)"),
            ("E_kin", "kappa_n (2 r_L)^2", "kinetic energy"), ("E_pot", "kappa_n (2 r_L)^2", "elastic energy"),
            ("E_ratio", D, "E_kin / E_pot (NA where E_pot = 0); for an arrow: the trace's ratio at its time")],
            rows, notes=[f"trace: /jamlines/trace, every {max(strides)}-th sample at most "
                         f"(--max-trace-points {maxp} per run)",
                         "arrow time: the frame of the dn/dphi peak on the unloading branch (jamlines transitions)"])

    # Fig. 3: n_L, n_S against phi (unloading)
    def fig03(self):
        stem = "fig03_fraction_jammed"
        runs = self.usable(stem, lambda r: r.branch())
        fig, axes = grid(len(runs))
        rows = []
        for k, (ax, r) in enumerate(zip(axes, runs)):
            t, idx = r.series, r.branch()
            phi, nl, ns = t["phi"][idx], t["n_L"][idx], t["n_S"][idx]
            ax.plot(phi, nl, "-", color=C_L, label="$n_L$")
            ax.plot(phi, ns, "-", color=C_S, label="$n_S$")
            mark_transitions(ax, r)
            ax.set_xlabel(r"$\phi$")
            ax.set_ylabel("fraction of non-rattlers")
            ax.set_ylim(-0.03, 1.08)
            panel_letter(ax, k, r.label)
            rows += [[r.key(), r.delta, r.x_s, phi[i], nl[i], ns[i]] for i in range(idx.size)]
        figure_legend(fig, axes)
        self.save(fig, stem, "fractions of large and small particles in the jammed network against phi", [
            ("run", "-", "run name"), ("delta", D, "size ratio"), ("x_s", D, "realised X_S"),
            ("phi", D, "volume fraction"), ("n_L", D, "large non-rattlers / N_L"), ("n_S", D, "small non-rattlers / N_S")],
            rows, notes=["unloading branch; non-rattlers = the 4-core of the contact graph (docs/conventions.md §4)",
                         "arrows: phi_J of the first (open) and second (solid) transition"])

    # Fig. 4: dn/dphi (five-point) with the peaks
    def fig04(self):
        stem = "fig04_dn_dphi"
        runs = self.usable(stem, lambda r: r.transitions)
        fig, axes = grid(len(runs))
        rows = []
        for k, (ax, r) in enumerate(zip(axes, runs)):
            dv = r.transitions["derivative"]
            phi = nan_if_none(dv["phi"])
            dl = nan_if_none(dv.get("dn_L_dphi") or [None] * phi.size)
            ds = nan_if_none(dv.get("dn_S_dphi") or [None] * phi.size)
            ax.plot(phi, dl, "-", color=C_L, label=r"$dn_L/d\phi$")
            ax.plot(phi, ds, "-", color=C_S, label=r"$dn_S/d\phi$")
            mark_transitions(ax, r)
            sec = r.transitions.get("second")
            if sec and finite(sec.get("phi_J")):
                # The paper's inset: a zoom on the second (n_S) peak.
                pj = sec["phi_J"]
                w = max(0.015, 4 * (sec["peak"].get("fwhm") or 0.0))
                m = (phi > pj - w) & (phi < pj + w)
                # The vertical scale from the second peak's side only (the first may be close).
                pj1 = r.phi_j("first")
                side = m & (phi > 0.5 * (pj + pj1)) if finite(pj1) else m
                if m.sum() >= 3 and side.sum() >= 2:
                    ins = ax.inset_axes([0.5, 0.42, 0.47, 0.38])
                    ins.plot(phi[m], ds[m], "-", color=C_S)
                    ins.plot(phi[m], dl[m], "-", color=C_L, lw=0.8)
                    ins.axvline(pj, color="k", lw=0.6, ls="--")
                    lo, hi = np.nanmin(np.r_[ds[side], dl[side]]), np.nanmax(np.r_[ds[side], dl[side]])
                    pad = 0.1 * (hi - lo if hi > lo else 1.0)
                    ins.set_ylim(lo - pad, hi + pad)
                    ins.set_xlim(phi[m].min(), phi[m].max())
                    ins.tick_params(labelsize=6)
                    ins.set_title(r"zoom: second peak (dashed: $\phi_J$)", fontsize=6)
            ax.set_xlabel(r"$\phi$")
            ax.set_ylabel(r"$dn/d\phi$")
            panel_letter(ax, k, r.label)
            rows += [[r.key(), r.delta, r.x_s, phi[i], dl[i], ds[i]] for i in range(phi.size)]
        figure_legend(fig, axes)
        self.save(fig, stem, "five-point derivatives dn_L/dphi, dn_S/dphi against phi (unloading)", [
            ("run", "-", "run name"), ("delta", D, "size ratio"), ("x_s", D, "realised X_S"),
            ("phi", D, "volume fraction"), ("dn_L_dphi", D, "d n_L / d phi"), ("dn_S_dphi", D, "d n_S / d phi")],
            rows, notes=["from jamlines transitions --json (five-point differences, non-uniform grid form)",
                         "arrows: phi_J of the first (open) and second (solid) transition; inset: zoom on the "
                         "second peak"])

    # --- sweep figures -----------------------------------------------------------------------
    def _x_axis(self, ax):
        ax.set_xlabel("$X_S$")
        if self.args.full_xs:
            ax.set_xlim(-0.02, 1.02)

    def fig05(self):
        self._sweep_panels("fig05_jamming_density", "jamming density phi_J against X_S; Furnas model",
                           [("phi_J_1", "phi_J_2", r"$\phi_J$", D, "phi_J (peak of dn/dphi, unloading)")],
                           refs=[(PHI_RCP, "--", r"$\phi_J^{\rm mono}$ = 0.64", None)], furnas=PHI_RCP,
                           line_ends=True)

    def line_ends(self):
        """Bracketed X_S^o and X_S* readings of diagram_summary.tsv (beside the diagram, or
        --diagram-summary): [(key, quantity, value, err_grid)]; [] when there is none."""
        path = self.args.diagram_summary or os.path.join(os.path.dirname(os.path.abspath(self.args.diagram)),
                                                         "diagram_summary.tsv")
        if not os.path.exists(path):
            return [], None
        s = read_table(path)
        out = []
        for i in range(len(s)):
            if s["quantity"][i] in ("X_S_o", "X_S_star") and s["status"][i] == "bracketed" and finite(s["value"][i]):
                out.append(((s["delta"][i], int(s["N"][i])), s["quantity"][i], s["value"][i], s["err_grid"][i]))
        return out, path

    def _sweep_cols(self, qs):
        if self.diagram is not None:
            c = [("kind", "-", "diagram (a (delta, X_S, N) row pair of diagram.tsv) or model (a line)"),
                 ("delta", D, "size ratio"), ("N", "-", "number of particles"), ("xs", D, "requested X_S"),
                 ("x_s", D, "realised X_S (the horizontal position)"),
                 ("n_points", "-", "seeds (runs) at the point")]
            for q, unit, meaning in qs:
                c += [(q, unit, meaning + " (mean over seeds)"),
                      (q + "_sem", unit, "standard error over seeds (the error bar; NA with one seed)"),
                      (q + "_n", "-", "seeds with a value")]
            return c
        c = [("kind", "-", "sweep (a (delta, X_S) group of points) or model (a line)"),
             ("delta", D, "size ratio"), ("x_s", D, "realised X_S (mean over seeds)"),
             ("n_points", "-", "points (seeds) with status ok in the group")]
        for q, unit, meaning in qs:
            c += [(q, unit, meaning + " (mean over seeds)"), (q + "_sd", unit, "standard deviation over seeds"),
                  (q + "_count", "-", "seeds with a value")]
        return c

    def _sweep_rows(self, groups, qs):
        head = (lambda g: ["diagram", g["delta"], g["N"], g["xs"], g["x_s"], g["n_points"]]) \
            if self.diagram is not None else (lambda g: ["sweep", g["delta"], g["x_s"], g["n_points"]])
        return [head(g) + sum(([g[q], g[q + "_err"], g[q + "_count"]] for q in qs), []) for g in groups]

    def _model_row(self, cols, x, name, value):
        r = [math.nan] * len(cols)
        names = [c[0] for c in cols]
        r[0], r[names.index("x_s")], r[names.index("n_points")], r[names.index(name)] = "model", x, 0, value
        return r

    def _sweep_notes(self):
        if self.diagram is not None:
            made = self.diagram.comment_value(r"^made by: (.*)$")
            commit = self.diagram.comment_value(r"^commit: (.*)$")
            return [f"from {self.args.diagram} (scripts/diagram.py): seed means; open symbols: first transition, "
                    "solid: second",
                    f"the diagram was made by: {made or 'unknown'} (commit {commit or 'unknown'})",
                    "error bars: standard error of the mean over seeds (none where a point has one seed)"]
        return [f"from {self.sweep_path}; open symbols: first transition, solid: second",
                "error bars: standard deviation over seeds when a group has several, else none (or the fit error "
                "where stated)"]

    def _sweep_panels(self, stem, title, panels, refs=(), err=None, logy=False, furnas=None, ylabel_prefix="",
                      line_ends=False):
        """panels: (q1, q2, ylabel, unit, meaning) per panel."""
        qs = [q for p in panels for q in p[:2] if q]
        if self.diagram is not None:
            err = None  # the seed sem only; a one-seed point gets no bar
        errq = [e for e in (err or {}).values() if e]
        groups = self.sweep_groups(qs + errq)
        styles = delta_styles({g["key"] for g in groups})
        fig, axes = grid(len(panels), w=3.3 if len(panels) > 1 else 4.6, h=2.7 if len(panels) > 1 else 3.3,
                         max_cols=3)
        fl = None
        if furnas is not None:
            fl = self.furnas(furnas)
        for k, (ax, (q1, q2, ylabel, unit, meaning)) in enumerate(zip(axes, panels)):
            if fl is not None:
                ax.plot(fl[0], fl[1], "-", color="k", lw=1.0, label=f"Furnas, $\\phi_{{RCP}}$ = {furnas}")
            for (yv, ls, lab, on) in refs:
                if on is None or k in on:
                    ax.axhline(yv, color="0.4", ls=ls, lw=0.8, label=lab)
            self.sweep_scatter(ax, groups, q1, q2, styles, err=err)
            if logy:
                ax.set_yscale("log")
            self._x_axis(ax)
            ax.set_ylabel(ylabel)
            if logy:
                log_minor_labels(ax)
            if len(panels) > 1:
                panel_letter(ax, k, ylabel.split(" [")[0] + (" (log scale)" if logy else ""))
        nleg = len({g["key"] for g in groups}) + 2 + len(refs) + (fl is not None)
        figure_legend(fig, axes, extra=TRANSITION_KEYS, ncol=min(4 if len(panels) > 1 else 3, nleg))
        cols = []
        for q1, q2, ylabel, unit, meaning in panels:
            for q, w in ((q1, "first"), (q2, "second")):
                if q:
                    cols.append((q, unit, f"{meaning}, {w} transition"))
        for q in errq:
            cols.append((q, PU, "fit error of the corresponding K (propagated)"))
        names = [c[0] for c in cols]
        rows = self._sweep_rows(groups, names)
        allcols = self._sweep_cols(cols)
        notes = self._sweep_notes()
        if fl is not None:
            notes.append(f"Furnas lines (docs/conventions.md §6) meet at X_S* = {fl[2]['x_star']:.4f}, phi = "
                         f"{fl[2]['phi_at_x_star']:.4f}")
            allcols.append(("phi_furnas", D, f"Furnas model with phi_RCP = {furnas} (jamlines model furnas)"))
            rows = [r + [math.nan] for r in rows]
            rows += [self._model_row(allcols, fl[0][i], "phi_furnas", fl[1][i]) for i in range(fl[0].size)]
        if line_ends and self.diagram is not None:
            ends, path = self.line_ends()
            ax = axes[0]
            trans = matplotlib.transforms.blended_transform_factory(ax.transData, ax.transAxes)
            for key, q, x, e in ends:
                if key not in styles:
                    continue
                col = styles[key][0]
                y = 0.04 if q == "X_S_star" else 0.96
                ax.errorbar([x], [y], xerr=[e if finite(e) else 0.0], transform=trans, ls="", color=col,
                            marker="^" if q == "X_S_star" else "v", ms=7, mfc=col, mec="k", mew=0.5, capsize=2,
                            clip_on=False, zorder=6)
            # The paper's readings at delta = 0.15 (Sec. III): X_S^o = 0.1, X_S* ~ 0.21.
            ax.axvline(0.1, color="0.55", ls="-.", lw=0.7, label=r"paper, δ = 0.15: $X_S^\circ$ = 0.1")
            ax.axvline(0.21, color="0.55", ls=(0, (1, 2)), lw=0.9, label=r"paper, δ = 0.15: $X_S^*$ ≈ 0.21")
            if ends:
                ax.plot([], [], ls="", marker="v", color="0.4", mec="k", ms=7, label=r"$X_S^\circ$ (diagram_summary)")
                ax.plot([], [], ls="", marker="^", color="0.4", mec="k", ms=7, label=r"$X_S^*$ (diagram_summary)")
            allcols.append(("x_s_err", D, "X_S_o / X_S_star rows: grid uncertainty of the reading (horizontal bar)"))
            rows = [r + [math.nan] for r in rows]
            for key, q, x, e in ends:
                r = self._model_row(allcols, x, "x_s_err", e)
                r[0], r[1], r[2] = q, key[0], key[1]
                rows.append(r)
            notes.append(("triangles at the top / bottom edge: X_S^o / X_S* of " + path +
                          " where bracketed by the grid (bounds are not drawn)") if path else
                         "no diagram_summary.tsv beside the diagram: X_S^o, X_S* not drawn")
            notes.append("vertical lines: the paper's X_S^o = 0.1 and X_S* ~ 0.21 at delta = 0.15 (Sec. III)")
            fig.legends.clear()
            figure_legend(fig, axes, extra=TRANSITION_KEYS, ncol=3)
        self.save(fig, stem, title, allcols, rows, notes=notes)

    def fig06(self):
        self._sweep_panels("fig06_mean_overlaps", "mean overlap per contact type at the transitions against X_S", [
            ("alpha_LL_1", "alpha_LL_2", r"$\langle\alpha_{LL}\rangle$ [$2r_L$]", "2 r_L", "mean LL overlap"),
            ("alpha_LS_1", "alpha_LS_2", r"$\langle\alpha_{LS}\rangle$ [$2r_L$]", "2 r_L", "mean LS overlap"),
            ("alpha_SS_1", "alpha_SS_2", r"$\langle\alpha_{SS}\rangle$ [$2r_L$]", "2 r_L", "mean SS overlap")],
            logy=True)

    def fig07(self):
        self._sweep_panels("fig07_jamming_density_nonrattlers",
                           "jamming density without rattlers against X_S; Furnas with phi_RCP = 0.61",
                           [("phi_tilde_1", "phi_tilde_2", r"$\tilde\phi_J$", D, "phi~_J")],
                           refs=[(PHI_RCP, "--", r"$\phi_J^{\rm mono}$ = 0.64", None),
                                 (PHI_RCP_TILDE, ":", r"$\tilde\phi_J^{\rm mono}$ = 0.61", None)],
                           furnas=PHI_RCP_TILDE)

    def fig08(self):
        self._sweep_panels("fig08_partial_jamming_density", "partial jamming densities phi~_L, phi~_S against X_S", [
            ("phi_tilde_L_1", "phi_tilde_L_2", r"$\tilde\phi_L$", D, "phi~_L"),
            ("phi_tilde_S_1", "phi_tilde_S_2", r"$\tilde\phi_S$", D, "phi~_S")])

    def fig09(self):
        self._sweep_panels("fig09_partial_contact_numbers", "partial contact numbers without rattlers against X_S", [
            ("Z_tilde_LL_1", "Z_tilde_LL_2", r"$\tilde Z_{LL}$", D, "LL contacts per large non-rattler"),
            ("Z_tilde_LS_1", "Z_tilde_LS_2", r"$\tilde Z_{LS}$", D, "LS contacts per large non-rattler"),
            ("Z_tilde_SS_1", "Z_tilde_SS_2", r"$\tilde Z_{SS}$", D, "SS contacts per small non-rattler"),
            ("Z_tilde_SL_1", "Z_tilde_SL_2", r"$\tilde Z_{SL}$", D, "SL contacts per small non-rattler"),
            ("Z_tilde_1", "Z_tilde_2", r"$\tilde Z$", D, "contacts per non-rattler")],
            refs=[(Z_ISO, "--", r"$Z_{\rm iso}$ = 6", {0, 4})])

    def fig12(self):
        err = {"K_1": "K_err_1", "K_2": "K_err_2", "K_L_1": "K_L_err_1", "K_L_2": "K_L_err_2",
               "K_S_1": "K_S_err_1", "K_S_2": "K_S_err_2"}
        self._sweep_panels("fig12_bulk_modulus_xs", "bulk moduli K_L, K_S and K at phi_J + 0.01 against X_S", [
            ("K_L_1", "K_L_2", r"$K_L$ " + PU_TEX, PU, "K_L at phi_J + 0.01"),
            ("K_S_1", "K_S_2", r"$K_S$ " + PU_TEX, PU, "K_S at phi_J + 0.01"),
            ("K_1", "K_2", r"$K$ " + PU_TEX, PU, "K (total) at phi_J + 0.01")],
            refs=[(K_MONO, "--", r"$K_{\rm mono}$ = 0.76 (paper)", {2})], err=err)

    # --- pressures and moduli of single runs -------------------------------------------------
    def _k_curve(self, r, part):
        """K(phi) of one part from the fits: the first transition's fit between phi_J1 and phi_J2,
        the second transition's fit above phi_J2 (when there is one). Returns phi, K, K5, which."""
        m = r.modulus
        trs = {t["transition"]: t for t in m["transitions"]}
        first = trs.get("first")
        if first is None:
            raise Missing(f"{r.name}: modulus.json has no first transition")
        phi = nan_if_none(first["phi"])

        def curves(t):
            for p in t["parts"]:
                if p["name"] == part:
                    return nan_if_none(p["K_fit_curve"]), nan_if_none(p["K_five_point_curve"])
            return None

        c1 = curves(first)
        if c1 is None:
            return None
        k, k5 = c1[0].copy(), c1[1].copy()
        which = np.full(phi.size, "first", dtype=object)
        sec = trs.get("second")
        if sec is not None and curves(sec) is not None:
            c2 = curves(sec)
            above = phi > sec["phi_ref"]
            k[above] = c2[0][above]
            which[above] = "second"
        return phi, k, k5, which

    def _pressure_panels(self, stem, title, parts, colors, labels, ylabel):
        runs = self.usable(stem, lambda r: r.branch())
        fig, axes = grid(len(runs))
        rows = []
        for k, (ax, r) in enumerate(zip(axes, runs)):
            t, idx = r.series, r.branch()
            phi = t["phi"][idx]
            vals = [t[p][idx] for p in parts]
            for p, v, c, l in zip(parts, vals, colors, labels):
                ax.plot(phi, v, "-", color=c, label=l)
            mark_transitions(ax, r)
            ax.set_xlabel(r"$\phi$")
            ax.set_ylabel(ylabel)
            panel_letter(ax, k, r.label)
            rows += [[r.key(), r.delta, r.x_s, phi[i]] + [v[i] for v in vals] for i in range(idx.size)]
        figure_legend(fig, axes)
        cols = [("run", "-", "run name"), ("delta", D, "size ratio"), ("x_s", D, "realised X_S"),
                ("phi", D, "volume fraction")] + [(p, PU, f"pressure {p}") for p in parts]
        self.save(fig, stem, title, cols, rows,
                  notes=["unloading branch; static (elastic) stress; P_L = P_LL + P_LS/2, P_S = P_SS + P_LS/2 "
                         "so that P_L + P_S = P (docs/conventions.md §4; Appendix B counts mixed contacts twice)",
                         "arrows: phi_J of the first (open) and second (solid) transition"])

    def fig10(self):
        self._pressure_panels("fig10_species_pressure", "species pressures P_L, P_S against phi", ["P_L", "P_S"],
                              [C_L, C_S], ["$P_L$", "$P_S$"], "pressure " + PU_TEX)

    def _modulus_panels(self, stem, title, parts, colors, labels, ylabel, runs=None, axes=None, fig=None):
        rows = []
        for k, (ax, r) in enumerate(zip(axes, runs)):
            top = []
            for p, c, l in zip(parts, colors, labels):
                cur = self._k_curve(r, p)
                if cur is None:
                    continue
                phi, kk, k5, which = cur
                # The vertical range from the fits and the bulk of the noisy five-point values.
                if np.isfinite(kk).any():
                    top.append(np.nanmax(kk))
                if np.isfinite(k5).any():
                    top.append(np.nanpercentile(k5, 97))
                ax.plot(phi, kk, "-", color=c, label=l + " from the fit")
                ax.plot(phi, k5, ".", color=c, ms=2.0, alpha=0.45, label=l + r": $\phi\,dP/d\phi$ of the data")
                ax.set_xlim(phi.min(), phi.max() + 0.02 * (phi.max() - phi.min()))
                rows += [[r.key(), r.delta, r.x_s, p, phi[i], kk[i], k5[i], which[i]] for i in range(phi.size)]
            mark_transitions(ax, r)
            ax.set_xlabel(r"$\phi$")
            ax.set_ylabel(ylabel)
            ax.set_ylim(0, 1.15 * max(top) if top and max(top) > 0 else None)
        cols = [("run", "-", "run name"), ("delta", D, "size ratio"), ("x_s", D, "realised X_S"),
                ("part", "-", "which modulus"), ("phi", D, "volume fraction"),
                ("K_fit", PU, "K = phi P0 a (phi - phi_J)^(a-1) from the part's power-law fit (line)"),
                ("K_five_point", PU, "phi dP/dphi of the data, five-point (dots, the cross-check)"),
                ("fit_of", "-", "the fit used: first transition's (phi_J1 < phi <= phi_J2) or second's")]
        return cols, rows

    def _both(self, diagram_fn, runs_fn, stem):
        """Figs. 11, 14: the diagram version with --diagram, the single-run version with runs."""
        if self.diagram is None:
            return runs_fn()
        diagram_fn()
        if self.runs:
            try:
                runs_fn()
            except Skip as e:
                self.note(stem, "note", f"single-run version skipped: {e}")
        else:
            self.note(stem, "note", "single-run version not made (no --run, no sweep point)")

    def fig11(self):
        self._both(self.fig11_diagram, self.fig11_runs, "fig11")

    def fig14(self):
        self._both(self.fig14_diagram, self.fig14_runs, "fig14")

    def fig11_diagram(self):
        """Fig. 11 from the diagram: K_L, K_S (and K) at phi_J + 0.01 of every point, against the phi
        where they are read, one panel per delta: the moduli along the transition lines."""
        stem = "fig11_species_modulus_lines"
        qs = ["phi_K_1", "phi_K_2", "K_L_1", "K_L_2", "K_S_1", "K_S_2", "K_1", "K_2"]
        groups = self.diagram_groups(qs)
        keys = sorted({g["key"] for g in groups})
        fig, axes = grid(len(keys), w=3.4, h=2.7)
        rows = []
        parts = [("K_L", C_L, "$K_L$"), ("K_S", C_S, "$K_S$"), ("K", "0.35", "$K = K_L + K_S$")]
        for k, (ax, key) in enumerate(zip(axes, keys)):
            gs = sorted([g for g in groups if g["key"] == key], key=lambda g: g["x_s"])
            for t, filled, ls in ((1, False, "-"), (2, True, ":")):
                x = np.array([g[f"phi_K_{t}"] for g in gs])
                xe = np.array([g[f"phi_K_{t}_err"] for g in gs])
                for part, col, lab in parts:
                    y = np.array([g[f"{part}_{t}"] for g in gs])
                    ye = np.array([g[f"{part}_{t}_err"] for g in gs])
                    m = np.isfinite(x) & np.isfinite(y)
                    if not m.any():
                        continue
                    ax.errorbar(x[m], y[m], xerr=np.where(np.isfinite(xe[m]), xe[m], 0.0),
                                yerr=np.where(np.isfinite(ye[m]), ye[m], 0.0), ls=ls, lw=0.5, color=col, marker="o",
                                ms=4.5, mfc=col if filled else "white", mec=col, capsize=2,
                                label=lab if t == 1 else None)
                for g in gs:
                    if finite(g[f"phi_K_{t}"]) and finite(g[f"K_{t}"]):
                        ax.annotate(f"{g['xs']:g}", (g[f"phi_K_{t}"], g[f"K_{t}"]), textcoords="offset points",
                                    xytext=(3, 3), fontsize=6, color="0.3")
                    rows.append(["diagram", g["delta"], g["N"], g["xs"], g["x_s"], t, g["n_points"],
                                 g[f"K_{t}_count"], g[f"phi_K_{t}"], g[f"phi_K_{t}_err"]] +
                                sum(([g[f"{p}_{t}"], g[f"{p}_{t}_err"]] for p, _, _ in parts), []))
            ax.axhline(K_MONO, color="0.4", ls="--", lw=0.8, label=r"$K_{\rm mono}$ = 0.76 (paper)")
            ax.set_xlabel(r"$\phi = \phi_J + 0.01$")
            ax.set_ylabel("bulk modulus " + PU_TEX)
            panel_letter(ax, k, gs[0]["label"])
        figure_legend(fig, axes, extra=TRANSITION_KEYS, ncol=3)
        cols = [("kind", "-", "diagram (a row of diagram.tsv)"), ("delta", D, "size ratio"),
                ("N", "-", "number of particles"), ("xs", D, "requested X_S (the small numbers by the points)"),
                ("x_s", D, "realised X_S"), ("transition", "-", "1 first (open), 2 second (solid)"),
                ("n_points", "-", "seeds at the point"), ("n_K", "-", "seeds with a K at this transition"),
                ("phi_K", D, "phi where K is read, phi_J + 0.01 (mean over seeds; horizontal position)"),
                ("phi_K_sem", D, "its standard error over seeds (horizontal error bar)")]
        for p, _, _ in parts:
            cols += [(p, PU, f"{p} at phi_J + 0.01, mean over seeds"),
                     (p + "_sem", PU, "its standard error over seeds (vertical error bar; NA with one seed)")]
        self.save(fig, stem, "bulk moduli K_L, K_S, K along the transition lines against phi (diagram)", cols, rows,
                  notes=self._sweep_notes()[:2] + [
                      "the paper's Fig. 11 draws K_L(phi), K_S(phi) of four runs; here each diagram point gives K_L, "
                      "K_S and K where the diagram reads them (phi_J + 0.01), so the panels trace the moduli along "
                      "the first (open) and second (solid) transition lines; the numbers are the requested X_S",
                      "error bars: standard error over seeds, vertical (K) and horizontal (phi_J); K_mono = 0.76 is "
                      "the paper's monodisperse value (docs/conventions.md §5 on the factor between codes)"])

    def fig14_diagram(self):
        """Fig. 14 from the diagram: the contact-type moduli K_LL, K_SS, K_LS at phi_J + 0.01 against X_S."""
        self._sweep_panels("fig14_contact_type_modulus_xs",
                           "bulk moduli per contact type K_LL, K_SS, K_LS at phi_J + 0.01 against X_S (diagram)", [
                               ("K_LL_1", "K_LL_2", r"$K_{LL}$ " + PU_TEX, PU, "K_LL at phi_J + 0.01"),
                               ("K_SS_1", "K_SS_2", r"$K_{SS}$ " + PU_TEX, PU, "K_SS at phi_J + 0.01"),
                               ("K_LS_1", "K_LS_2", r"$K_{LS}$ " + PU_TEX, PU, "K_LS at phi_J + 0.01")])

    def fig11_runs(self):
        stem = "fig11_species_modulus"
        runs = self.usable(stem, lambda r: r.modulus)
        fig, axes = grid(len(runs))
        for k, (ax, r) in enumerate(zip(axes, runs)):
            panel_letter(ax, k, r.label)
        cols, rows = self._modulus_panels(stem, "", ["K_L", "K_S"], [C_L, C_S], ["$K_L$", "$K_S$"],
                                          "bulk modulus " + PU_TEX, runs=runs, axes=axes, fig=fig)
        figure_legend(fig, axes)
        self.save(fig, stem, "bulk moduli K_L, K_S against phi", cols, rows, notes=[
            "unloading branch; jamlines modulus --curve: each part fitted above the transition's phi_J",
            "vertical range: the fits and the 97th percentile of the five-point values (a few noisy five-point "
            "values may be off-scale)",
            "arrows: phi_J of the first (open) and second (solid) transition"])

    def fig14_runs(self):
        stem = "fig14_contact_type_pressure_modulus"
        runs = self.usable(stem, lambda r: (r.branch(), r.modulus))
        if len(runs) > MAX_COLUMNS:
            self.note(stem, "note", f"{len(runs)} runs: only the first {MAX_COLUMNS} are drawn")
            runs = runs[:MAX_COLUMNS]
        n = len(runs)
        fig, axes = plt.subplots(2, n, figsize=(3.3 * n + 0.3, 5.4), squeeze=False, layout="constrained")
        rows_p = []
        types = ["LL", "SS", "LS"]
        for j, r in enumerate(runs):
            ax = axes[0, j]
            t, idx = r.series, r.branch()
            phi = t["phi"][idx]
            for ty in types:
                ax.plot(phi, t["P_" + ty][idx], "-", color=TYPE_COLOR[ty], label=f"$P_{{{ty}}}$")
            mark_transitions(ax, r)
            ax.set_xlabel(r"$\phi$")
            ax.set_ylabel("pressure " + PU_TEX)
            panel_letter(ax, j, r.label)
            panel_letter(axes[1, j], n + j, r.label)
            rows_p += [[r.key(), r.delta, r.x_s, "P_" + ty, phi[i], t["P_" + ty][idx][i], math.nan, "data"]
                       for ty in types for i in range(idx.size)]
        cols, rows_k = self._modulus_panels(stem, "", ["K_LL", "K_SS", "K_LS"], [TYPE_COLOR[x] for x in types],
                                            ["$K_{LL}$", "$K_{SS}$", "$K_{LS}$"], "bulk modulus " + PU_TEX,
                                            runs=runs, axes=axes[1], fig=fig)
        cols = cols[:4] + [("phi", D, "volume fraction"),
                           ("value", PU, "pressure P_ij (top row) or K_ij from the fit (bottom row, line)"),
                           ("K_five_point", PU, "K_ij = phi dP_ij/dphi of the data, five-point (dots)"),
                           ("fit_of", "-", "data (a pressure), or the fit used for K: first / second transition")]
        figure_legend(fig, axes.ravel())
        self.save(fig, stem, "pressures and bulk moduli per contact type against phi", cols, rows_p + rows_k, notes=[
            "unloading branch; P_LS counts each mixed contact once (P = P_LL + P_SS + P_LS)",
            "bottom row: vertical range from the fits and the 97th percentile of the five-point values",
            "arrows: phi_J of the first (open) and second (solid) transition"])

    # Figs. 15-16: the fit-range scans
    def _fit_scan(self, stem, title, runs):
        if len(runs) > MAX_COLUMNS:
            self.note(stem, "note", f"{len(runs)} runs: only the first {MAX_COLUMNS} are drawn")
            runs = runs[:MAX_COLUMNS]
        n = len(runs)
        fig, axes = plt.subplots(4, n, figsize=(3.3 * n + 0.3, 9.4), squeeze=False, layout="constrained")
        rows = []
        qcol = {"P": C_P, "P_L": C_L, "P_S": C_S}
        qtex = {"P": "$P$", "P_L": "$P_L$", "P_S": "$P_S$"}
        for j, r in enumerate(runs):
            t, idx = r.series, r.branch()
            phi = t["phi"][idx]
            a_p, a_j, a_a, a_0 = axes[:, j]
            scale = {a_j: [], a_a: [], a_0: []}  # values that set each panel's vertical range
            for q in ("P", "P_L", "P_S"):
                try:
                    f = r.fit(q)
                except Missing as e:
                    self.note(stem, "note", str(e))
                    continue
                c = qcol[q]
                p = t[q][idx]
                a_p.plot(phi, p, ".", ms=2.2, color=c, label=qtex[q] + " (data)")
                rows += [[r.key(), q, "data", phi[i], p[i]] + [math.nan] * 10 for i in range(idx.size)]
                ch = f.get("chosen")
                if ch and finite(ch["fit"].get("phi_J")):
                    ff = ch["fit"]
                    # Solid over the fitted range, dashed where the chosen fit is extrapolated.
                    xx = np.linspace(ff["phi_J"], phi.max(), 150)
                    yy = ff["P0"] * np.clip(xx - ff["phi_J"], 0, None) ** ff["a"]
                    inside = xx <= ch["phi_max"]
                    a_p.plot(xx[inside], yy[inside], "-", color=c, lw=1.0)
                    a_p.plot(xx[~inside], yy[~inside], "--", color=c, lw=0.8)
                    rows += [[r.key(), q, "fit" if inside[i] else "fit_extrapolated", xx[i], yy[i]] +
                             [math.nan] * 10 for i in range(xx.size)]
                sc = f.get("scan", [])
                nn = np.array([s["n"] for s in sc])
                pm = nan_if_none([s["phi_max"] for s in sc])
                pj = nan_if_none([s["fit"].get("phi_J") for s in sc])
                aa = nan_if_none([s["fit"].get("a") for s in sc])
                p0 = nan_if_none([s["fit"].get("P0") for s in sc])
                err = [s["fit"].get("errors") or {} for s in sc]
                st = np.array([s["fit"].get("status") for s in sc], dtype=object)
                # Only converged fits are drawn (ill-conditioned ones as crosses); the others
                # stopped away from a minimum and their parameters mean nothing (all are in the table).
                conv, ill = st == "converged", st == "ill-conditioned"
                for ax, v in ((a_j, pj), (a_a, aa), (a_0, p0)):
                    ax.plot(pm[conv], v[conv], "o", ms=2.6, mfc="white", mec=c, mew=0.7, label=qtex[q] + " (scan)")
                    if ill.any():
                        ax.plot(pm[ill], v[ill], "x", ms=3, color=c, mew=0.6, label="ill-conditioned fit")
                    scale[ax].append(v[conv & (nn >= SCAN_SCALE_FROM) & np.isfinite(v)])
                if ch:
                    for ax, key in ((a_j, "phi_J"), (a_a, "a"), (a_0, "P0")):
                        if finite(ch["fit"].get(key)):
                            ax.plot([ch["phi_max"]], [ch["fit"][key]], "o", ms=6.5, color=c, mec="k", mew=0.6,
                                    label="chosen fit (plateau)")
                            scale[ax].append(np.array([ch["fit"][key]]))
                for i, s in enumerate(sc):
                    rows.append([r.key(), q, "scan", math.nan, math.nan, s["n"], pm[i], pj[i], err[i].get("phi_J"),
                                 aa[i], err[i].get("a"), p0[i], err[i].get("P0"), st[i],
                                 1 if ch and s["n"] == ch["n"] else 0])
            pj1 = r.phi_j("first")
            if finite(pj1):
                a_j.axhline(pj1, color="0.3", ls="--", lw=0.8, label=r"$\phi_J$ of the $dn/d\phi$ peak")
                scale[a_j].append(np.array([pj1]))
            a_a.axhline(A_MONO, color="0.3", ls=":", lw=0.9, label=r"$a_{\rm mono}$ = 1.25 (paper)")
            a_p.set_xlabel(r"$\phi$")
            a_p.set_ylabel("pressure " + PU_TEX)
            for ax, lab in ((a_j, r"fitted $\phi_J$"), (a_a, "exponent $a$"), (a_0, "$P_0$ " + PU_TEX)):
                ax.set_xlabel(r"$\phi_{\max}$ of the fit range")
                ax.set_ylabel(lab)
                # Robust range: the 5th-95th percentiles of each quantity's scan, widened, plus the
                # chosen fits and the reference line; outliers of unstable short fits go off-scale.
                parts, keep = scale[ax], []
                for v in parts:
                    if ax is a_0:
                        v = np.log(v[v > 0])
                    if v.size >= 5:
                        lo, hi = np.percentile(v, [5, 95])
                        keep.append(np.array([lo - 0.3 * (hi - lo), hi + 0.3 * (hi - lo)]))
                    elif v.size:
                        keep.append(v)
                if ax is a_0:
                    ax.set_yscale("log")
                if keep:
                    v = np.concatenate(keep)
                    lo, hi = float(v.min()), float(v.max())
                    pad = 0.05 * (hi - lo) if hi > lo else 0.05 * abs(hi) + 1e-3
                    lo, hi = lo - pad, hi + pad
                    ax.set_ylim((math.exp(lo), math.exp(hi)) if ax is a_0 else (lo, hi))
            for i, ax in enumerate((a_p, a_j, a_a, a_0)):
                panel_letter(ax, i * n + j, r.label)
        figure_legend(fig, axes.ravel(), ncol=4)
        cols = [("run", "-", "run name"), ("quantity", "-", "pressure fitted: P, P_L or P_S"),
                ("kind", "-", "data (a frame), fit / fit_extrapolated (the chosen fit's curve inside / beyond its "
                              "range) or scan (one fit range)"),
                ("phi", D, "volume fraction (data, fit)"), ("P", PU, "pressure (data) or P0 (phi - phi_J)^a (fit)"),
                ("n", "-", "scan: points in the fit range"), ("phi_max", D, "scan: upper end of the fit range"),
                ("phi_J", D, "scan: fitted phi_J"), ("phi_J_err", D, "its standard error"),
                ("a", D, "scan: fitted exponent"), ("a_err", D, "its standard error"),
                ("P0", PU, "scan: fitted prefactor"), ("P0_err", PU, "its standard error"),
                ("status", "-", "scan: fit status (only converged fits are drawn; ill-conditioned as crosses)"),
                ("chosen", "-", "1 for the fit chosen by the plateau rule")]
        self.save(fig, stem, title, cols, rows, notes=[
            "jamlines fit --quantity P|P_L|P_S --json: the first n points above the first transition's phi_J, "
            "n = 3, 4, ...; large symbols: the chosen (plateau) fit, drawn as the line in the top row",
            f"vertical ranges of the scan panels: 5th-95th percentiles (widened) of the fits with n >= "
            f"{SCAN_SCALE_FROM}, so unstable short fits may lie off-scale (all are in this table)",
            "dashed lines: phi_J from the dn/dphi peak; dotted: a_mono = 1.25 (the paper's monodisperse exponent)"])

    def fig15_16(self, which):
        stem = "fig15_fit_parameters_delta_large" if which == 15 else "fig16_fit_parameters_delta_small"
        cand = [r for r in self.runs if r.delta is not None and ((r.delta >= DELTA_SPLIT) == (which == 15))]
        if not cand:
            raise Skip(f"no run with delta {'>=' if which == 15 else '<'} {DELTA_SPLIT} (paper: delta = "
                       f"{'0.41' if which == 15 else '0.15'})")
        saved = self.runs
        self.runs = cand
        try:
            runs = self.usable(stem, lambda r: (r.branch(), r.fit("P")))
        finally:
            self.runs = saved
        self._fit_scan(stem, f"fits P = P0 (phi - phi_J)^a and the fit-range scan, delta "
                             f"{'>=' if which == 15 else '<'} {DELTA_SPLIT}", runs)

    def fig15(self):
        self.fig15_16(15)

    def fig16(self):
        self.fig15_16(16)

    # Fig. 13: restitution against delta (closed form)
    def fig13(self):
        stem = "fig13_restitution"
        if self.tools.check(need_producer=False):
            raise Skip(self.tools.check(need_producer=False))
        _, d = self.tools.json([self.tools.jamlines, "model", "restitution", "--json", "--delta-min", "0.05",
                                "--delta-max", "1", "--points", "400", "--gamma-n", repr(self.args.gamma_n)])
        delta = np.array([r["delta"] for r in d["rows"]])
        es = {k: nan_if_none([r[f"e_{k}"] for r in d["rows"]]) for k in ("LL", "LS", "SS")}
        fig, ax = plt.subplots(figsize=(4.2, 3.1), layout="constrained")
        for k in ("LL", "LS", "SS"):
            ax.plot(delta, es[k], "-", color=TYPE_COLOR[k], label=f"$e_{{{k}}}$")
        ax.axvline(0.15, color="0.4", ls="--", lw=0.8, label=r"$\delta$ = 0.15 (smallest used)")
        ss = d["overdamped_below"].get("SS")
        if finite(ss):
            ax.axvline(ss, color=C_S, ls=":", lw=0.8, label=f"$e_{{SS}}$ imaginary below δ = {ss:.4f}")
        ax.set_xlabel(r"size ratio $\delta = r_S/r_L$")
        ax.set_ylabel("restitution coefficient $e_{ij}$")
        ax.set_ylim(0, 1.02)
        ax.legend(loc="lower right")
        self.save(fig, stem, "restitution coefficients e_LL, e_LS, e_SS against delta", [
            ("delta", D, "size ratio"), ("e_LL", D, "LL restitution"), ("e_LS", D, "LS restitution"),
            ("e_SS", D, "SS restitution (NA: overdamped, t_c imaginary)")],
            [[delta[i], es["LL"][i], es["LS"][i], es["SS"][i]] for i in range(delta.size)],
            notes=[f"jamlines model restitution, kappa_n = 1, gamma_n = {self.args.gamma_n} (docs/conventions.md §2, Appendix A)"])

    # Fig. 17: P_ij against <alpha_ij>
    def fig17(self):
        stem = "fig17_pressure_vs_overlap"
        runs = self.usable(stem, lambda r: r.branch())
        fig, axes = grid(len(runs))
        rows = []
        for k, (ax, r) in enumerate(zip(axes, runs)):
            t, idx = r.series, r.branch()
            for ty in ("LL", "LS", "SS"):
                al, p = t["alpha_" + ty][idx], t["P_" + ty][idx]
                m = np.isfinite(al) & np.isfinite(p) & (p > 0)
                if m.sum() < 2:
                    continue
                # Trend line through the origin, P = s <alpha> (Appendix D: P_ij ~ Z_ij <alpha_ij>).
                s = float(np.sum(al[m] * p[m]) / np.sum(al[m] ** 2))
                ax.plot(al[m], p[m], ".", ms=2.5, color=TYPE_COLOR[ty], label=f"$P_{{{ty}}}$ (slope {s:.3g})")
                xx = np.array([0.0, al[m].max()])
                ax.plot(xx, s * xx, "-", color=TYPE_COLOR[ty], lw=0.7, alpha=0.7)
                rows += [[r.key(), r.delta, r.x_s, ty, al[i], p[i], s] for i in np.nonzero(m)[0]]
            ax.set_xlabel(r"mean overlap $\langle\alpha_{ij}\rangle$ [$2r_L$]")
            ax.set_ylabel(r"$P_{ij}$ " + PU_TEX)
            ax.legend(loc="upper left")
            panel_letter(ax, k, r.label)
        self.save(fig, stem, "contact-type pressures against mean overlaps", [
            ("run", "-", "run name"), ("delta", D, "size ratio"), ("x_s", D, "realised X_S"),
            ("type", "-", "contact type ij"), ("alpha", "2 r_L", "mean overlap <alpha_ij> of the frame"),
            ("P", PU, "pressure P_ij of the frame"), ("slope", PU + " / (2 r_L)", "trend line P = slope <alpha>, "
                                                                                 "least squares through 0")],
            rows, notes=["unloading frames with P_ij > 0"])

    # -----------------------------------------------------------------------------------------
    def make_all(self, only):
        figs = [(1, self.fig01), (2, self.fig02), (3, self.fig03), (4, self.fig04), (5, self.fig05),
                (6, self.fig06), (7, self.fig07), (8, self.fig08), (9, self.fig09), (10, self.fig10),
                (11, self.fig11), (12, self.fig12), (13, self.fig13), (14, self.fig14), (15, self.fig15),
                (16, self.fig16), (17, self.fig17)]
        failed = 0
        for num, fn in figs:
            if only and num not in only:
                continue
            stem = f"fig{num:02d}"
            try:
                fn()
                self.note(stem, "made", "")
            except Skip as e:
                plt.close("all")
                self.note(stem, "skipped", str(e))
            except (Missing, ToolError, TableError, KeyError, ValueError, TypeError, IndexError) as e:
                plt.close("all")
                failed += 1
                self.note(stem, "FAILED", f"{type(e).__name__}: {e}")
                if self.args.debug:
                    traceback.print_exc()
        with open(os.path.join(self.out, "figures.txt"), "w", encoding="utf-8") as f:
            f.write("# figures.py: what was made (figNN_name.png + .tsv) or skipped, and why\n")
            for n in self.run_notes:
                f.write(f"input\tnote\t{n}\n")
            for stem, status, text in self.log:
                f.write(f"{stem}\t{status}\t{text}\n")
        return failed


def main(argv=None):
    ap = argparse.ArgumentParser(prog=PROG, description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--run", action="append", default=[], metavar="DIR_OR_FILE",
                    help="a sweep point, a directory with run.h5 and/or series.tsv, or such a file (repeatable)")
    ap.add_argument("--sweep", help="sweep directory (or its sweep.tsv) made by sweep.py")
    ap.add_argument("--diagram", metavar="DIAGRAM_TSV",
                    help="diagram.tsv of scripts/diagram.py: Figs. 5-9, 12 from its seed means with standard-error "
                         "bars instead of --sweep, and diagram versions of Figs. 11 and 14 (moduli along the lines)")
    ap.add_argument("--diagram-summary", metavar="SUMMARY_TSV",
                    help="diagram_summary.tsv whose X_S^o, X_S* Fig. 5 marks (default: the one beside --diagram)")
    ap.add_argument("--out", required=True, help="output directory for figNN_name.png / .tsv")
    ap.add_argument("--bin", default=None, help="directory of the jamlines executables (default ./build/bin)")
    ap.add_argument("--only", default="", help="comma-separated figure numbers to make (default all)")
    ap.add_argument("--scene-n", type=int, default=6000, help="Fig. 1: total number of particles (paper: 6000)")
    ap.add_argument("--scene-deltas", default="0.15,0.41,0.73", help="Fig. 1: size ratios")
    ap.add_argument("--gamma-n", type=float, default=0.0136, help="Fig. 13: normal damping (paper: 0.0136)")
    ap.add_argument("--max-trace-points", type=int, default=1500,
                    help="Fig. 2: at most this many trace samples per run (every k-th), 0 = all")
    ap.add_argument("--full-xs", action="store_true", help="sweep figures: X_S axis from 0 to 1")
    ap.add_argument("--digits", type=int, default=7, help="significant digits in the TSV tables (default 7)")
    ap.add_argument("--dpi", type=int, default=130, help="PNG resolution, dots per inch (default 130)")
    ap.add_argument("--threads", type=int, default=1, help="threads for jamlines series when a run lacks series.tsv")
    ap.add_argument("--debug", action="store_true", help="print a traceback when a figure fails")
    args = ap.parse_args(argv)
    try:
        only = {int(x) for x in args.only.split(",") if x.strip()}
    except ValueError:
        print(f"{PROG}: error: --only: '{args.only}' is not a list of figure numbers", file=sys.stderr)
        return 2
    if any(not 1 <= x <= 17 for x in only):
        print(f"{PROG}: error: --only: figures are numbered 1..17", file=sys.stderr)
        return 2
    if not 3 <= args.digits <= 17:
        print(f"{PROG}: error: --digits must be in [3, 17]", file=sys.stderr)
        return 2
    if not 20 <= args.dpi <= 1200:
        print(f"{PROG}: error: --dpi must be in [20, 1200]", file=sys.stderr)
        return 2
    if args.scene_n < 2:
        print(f"{PROG}: error: --scene-n must be >= 2", file=sys.stderr)
        return 2
    try:
        ds = [float(x) for x in args.scene_deltas.split(",") if x.strip()]
        if not ds or any(not (0 < x <= 1) for x in ds):
            raise ValueError
    except ValueError:
        print(f"{PROG}: error: --scene-deltas: give size ratios in (0, 1], comma-separated", file=sys.stderr)
        return 2
    if not (args.gamma_n >= 0 and math.isfinite(args.gamma_n)):
        print(f"{PROG}: error: --gamma-n must be a non-negative number", file=sys.stderr)
        return 2
    if args.diagram and not os.path.isfile(args.diagram):
        print(f"{PROG}: error: --diagram {args.diagram}: no such file", file=sys.stderr)
        return 2
    if not args.run and not args.sweep and not args.diagram:
        print(f"{PROG}: note: no --run or --sweep: only the closed-form figures (1, 13) can be made", file=sys.stderr)
    tools = Tools(args.bin or default_bin_dir())
    why = tools.check(need_producer=False)
    if why:
        print(f"{PROG}: note: {why}; figures needing it are skipped, runs must hold their JSON files",
              file=sys.stderr)
    try:
        os.makedirs(args.out, exist_ok=True)
    except OSError as e:
        print(f"{PROG}: error: --out {args.out}: {e.strerror}", file=sys.stderr)
        return 2
    for src in args.run:
        if not os.path.exists(src):
            print(f"{PROG}: error: --run {src}: no such file or directory", file=sys.stderr)
            return 2
    f = Figures(args, tools)
    f.load_inputs()
    failed = f.make_all(only) + f.bad_inputs
    try:
        os.rmdir(os.path.join(args.out, "derived"))  # when no input needed derived files
    except OSError:
        pass
    made = sum(1 for _, s, _ in f.log if s == "made")
    print(f"{PROG}: {made} figures made in {args.out} ({failed} failed or unreadable inputs); see {os.path.join(args.out, 'figures.txt')}",
          file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
