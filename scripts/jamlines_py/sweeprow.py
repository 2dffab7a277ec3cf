"""sweeprow: the columns of sweep.tsv and one row of them from a point's files (point.json,
series.tsv, transitions.json, fit_*.json, modulus.json). Suffix _1 / _2: at the first /
second transition (NA when a point has no second transition)."""

import math
import os

from .tables import read_table
from .tools import read_json

D = "dimensionless"
PU = "kappa_n / (2 r_L)"  # unit of P and K (dimensionless P = 2 r_L P' / kappa_n)

# Quantities reported at each transition (jammed side, transitions.json "at_transition").
AT_TRANSITION = [
    ("phi_tilde", D, "phi~_J: volume fraction of non-rattlers"),
    ("phi_tilde_L", D, "phi~_L: large non-rattlers' volume fraction"),
    ("phi_tilde_S", D, "phi~_S: small non-rattlers' volume fraction"),
    ("Z", D, "mean contact number, all particles"),
    ("Z_tilde", D, "mean contact number of non-rattlers"),
    ("Z_tilde_LL", D, "LL contacts per large non-rattler, eq. (4)"),
    ("Z_tilde_LS", D, "LS contacts per large non-rattler, eq. (5)"),
    ("Z_tilde_SS", D, "SS contacts per small non-rattler, eq. (6)"),
    ("Z_tilde_SL", D, "SL contacts per small non-rattler, eq. (7)"),
    ("n_L", D, "fraction of large particles that are non-rattlers"),
    ("n_S", D, "fraction of small particles that are non-rattlers"),
    ("alpha_LL", "2 r_L", "mean overlap of LL contacts"),
    ("alpha_LS", "2 r_L", "mean overlap of LS contacts"),
    ("alpha_SS", "2 r_L", "mean overlap of SS contacts"),
]
FIT_PARTS = [("P", ""), ("P_L", "_L"), ("P_S", "_S")]
ERR = ("its error sqrt(stat^2 + sys^2): stat from the fit covariance, sys half the spread over the plateau "
       "window of fit ranges")
K_PARTS = ["K", "K_L", "K_S", "K_LL", "K_SS", "K_LS"]


def columns():
    c = [
        ("point", "-", "point directory name"),
        ("status", "-", "ok, or failed (see error)"),
        ("error", "-", "first error of the point's pipeline (NA when ok)"),
        ("delta", D, "size ratio r_S / r_L"),
        ("x_s_requested", D, "requested volume concentration of small particles X_S"),
        ("x_s", D, "realised X_S = N_S delta^3 / (N_L + N_S delta^3)"),
        ("seed", "-", "random seed"),
        ("n", "-", "number of particles N"),
        ("N_L", "-", "number of large particles"),
        ("N_S", "-", "number of small particles"),
        ("time_scale", "-", "factor on every protocol duration (1 = the paper's T ~ 12000)"),
        ("wall_s", "s", "wall-clock time of the point's stages that ran in the sweep that made it"),
        ("cpu_s", "s", "CPU time (user + system) of the producer, over all its sessions (NA: not measured)"),
        ("crystal_L_max", D, "largest fraction of crystal-like large particles on the unloading branch (series "
                             "column crystal_L; above ~0.5 the large particles have crystallised; NA: not in the "
                             "series)"),
    ]
    for t, name in ((1, "first"), (2, "second")):
        c += [
            (f"phi_J_{t}", D, f"phi_J of the {name} transition (peak of dn/dphi, unloading)"),
            (f"species_{t}", "-", f"species whose n peak gives the {name} transition"),
            (f"peak_height_{t}", D, "height of that dn/dphi peak"),
            (f"peak_fwhm_{t}", D, "full width at half maximum of that peak, in phi"),
            (f"peak_significance_{t}", "sigma", "peak prominence in standard deviations of its noise"),
            (f"E_ratio_{t}", D, "E_kin/E_pot at the first jammed-side frame"),
        ]
        c += [(f"{q}_{t}", u, f"{m}, at the {name} transition") for q, u, m in AT_TRANSITION]
    for q, s in FIT_PARTS:
        c += [
            (f"fit_status{s}", "-", f"status of the chosen fit {q} = P0 (phi - phi_J)^a above the first phi_J "
                                   "(outside-transition: its phi_J or a does not belong to the transition, values NA)"),
            (f"fit_n{s}", "-", f"points in the chosen fit of {q}"),
            (f"fit_phi_J{s}", D, f"phi_J of the fit of {q}"),
            (f"fit_phi_J{s}_err", D, ERR),
            (f"a{s}", D, f"exponent a of the fit of {q}"),
            (f"a{s}_err", D, ERR),
            (f"P0{s}", PU, f"prefactor P0 of the fit of {q}"),
            (f"P0{s}_err", PU, ERR),
        ]
    for t, name in ((1, "first"), (2, "second")):
        c.append((f"phi_K_{t}", D, f"phi where K is read: phi_J + 0.01 of the {name} transition"))
        for k in K_PARTS:
            c += [(f"{k}_{t}", PU, f"bulk modulus {k} = phi dP/dphi at phi_K_{t} (jamlines modulus: K = K_L + K_S "
                                   "from the species' fits, contact types as their shares); NA when failed"),
                  (f"{k}_err_{t}", PU, ERR + " (propagated to K)")]
    return c


def _get(d, *keys):
    for k in keys:
        if d is None:
            return None
        d = d.get(k) if isinstance(d, dict) else None
    return d


def realised_counts(series_path):
    """(N_L, N_S) of a series.tsv (first frame)."""
    t = read_table(series_path)
    nl, ns = t["N_L"], t["N_S"]
    if len(t) == 0 or not (math.isfinite(nl[0]) and math.isfinite(ns[0])):
        return None, None
    return int(nl[0]), int(ns[0])


def crystal_max(series_path):
    """The largest crystal_L of the unloading frames, None when the series has no such column."""
    t = read_table(series_path)
    if "crystal_L" not in t.names:
        return None
    vals = [c for c, ph in zip(t["crystal_L"], t["phase"]) if ph == "unloading" and math.isfinite(c)]
    return max(vals) if vals else None


def x_s_of(n_l, n_s, delta):
    """docs/conventions.md §1: X_S = N_S delta^3 / (N_L + N_S delta^3)."""
    if n_l is None or delta is None:
        return None
    d3 = delta ** 3
    den = n_l + n_s * d3
    return n_s * d3 / den if den > 0 else None


def cpu_seconds(point_dir):
    """User + system seconds of the producer from point_dir/produce.time (GNU time lines
    'elapsed user system', one per session); None when absent or unreadable."""
    path = os.path.join(point_dir, "produce.time")
    total, seen = 0.0, False
    try:
        with open(path) as f:
            for line in f:
                parts = line.split()
                if len(parts) == 3:
                    try:
                        total += float(parts[1]) + float(parts[2])
                        seen = True
                    except ValueError:
                        pass  # GNU time's "Command exited with non-zero status" lines
    except OSError:
        return None
    return total if seen else None


def row(point_dir, files, info):
    """One sweep.tsv row; `info` is point.json plus status/error/wall_s."""
    v = {c[0]: None for c in columns()}
    v["point"] = os.path.basename(os.path.normpath(point_dir))
    for k in ("status", "error", "delta", "x_s_requested", "seed", "n", "time_scale", "wall_s"):
        v[k] = info.get(k)
    v["cpu_s"] = cpu_seconds(point_dir)
    if os.path.exists(files.series):
        n_l, n_s = realised_counts(files.series)
        v["N_L"], v["N_S"] = n_l, n_s
        v["x_s"] = x_s_of(n_l, n_s, info.get("delta"))
        v["crystal_L_max"] = crystal_max(files.series)
    if os.path.exists(files.transitions):
        tr = read_json(files.transitions)
        for t, key in ((1, "first"), (2, "second")):
            x = tr.get(key)
            if not x:
                continue
            v[f"phi_J_{t}"] = x.get("phi_J")
            v[f"species_{t}"] = x.get("species")
            v[f"peak_height_{t}"] = _get(x, "peak", "height")
            v[f"peak_fwhm_{t}"] = _get(x, "peak", "fwhm")
            v[f"peak_significance_{t}"] = _get(x, "peak", "significance")
            v[f"E_ratio_{t}"] = _get(x, "energy_ratio", "E_kin_over_E_pot")
            for q, _, _ in AT_TRANSITION:
                v[f"{q}_{t}"] = _get(x, "at_transition", q, "value")
    for q, s in FIT_PARTS:
        path = files.fit(q)
        if not os.path.exists(path):
            continue
        f = read_json(path)
        if f.get("status") == "absent":
            v[f"fit_status{s}"] = "absent"
            continue
        ch = f.get("chosen")
        if not ch:
            v[f"fit_status{s}"] = "no-choice"
            continue
        fit = ch.get("fit", {})
        v[f"fit_status{s}"] = fit.get("status")
        check = ch.get("transition_check")
        if check not in (None, "ok"):
            # A fit whose phi_J or a does not belong to the transition is no result.
            v[f"fit_status{s}"] = "outside-transition"
            continue
        v[f"fit_n{s}"] = ch.get("n")
        v[f"fit_phi_J{s}"] = fit.get("phi_J")
        v[f"a{s}"] = fit.get("a")
        v[f"P0{s}"] = fit.get("P0")
        v[f"fit_phi_J{s}_err"] = _get(ch, "uncertainty", "phi_J", "total")
        v[f"a{s}_err"] = _get(ch, "uncertainty", "a", "total")
        v[f"P0{s}_err"] = _get(ch, "uncertainty", "P0", "total")
    if os.path.exists(files.modulus):
        m = read_json(files.modulus)
        for tr in m.get("transitions", []):
            t = {"first": 1, "second": 2}.get(tr.get("transition"))
            if t is None:
                continue
            v[f"phi_K_{t}"] = tr.get("phi_eval")
            for p in tr.get("parts", []):
                if p.get("name") in K_PARTS:
                    v[f"{p['name']}_{t}"] = p.get("K")
                    v[f"{p['name']}_err_{t}"] = p.get("error")
    return [v[c[0]] for c in columns()]
