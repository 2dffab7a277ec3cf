#!/usr/bin/python3
"""series_baseline: what a researcher would write without jamlines, as the speed baseline
of bench/analysis_bench: the per-frame quantities of `jamlines series` (same columns, same
conventions: docs/conventions.md §4) from a jamlines H5MD file, with scipy's periodic cKDTree for the
contacts and an iterative numpy rattler removal.

Run with /usr/bin/python3 (Debian's numpy, scipy and h5py).
  series_baseline.py RUN.h5 -o out.tsv [--frames A:B] [--k 4] [--damping] [--timing t.txt]
--timing writes the seconds spent per frame, wall and CPU (reading included, start-up excluded).
"""
import argparse
import sys
import time

import h5py
import numpy as np
from scipy.spatial import cKDTree

COLUMNS = ("frame step time phase phi phi_tilde phi_tilde_L phi_tilde_S N_L N_S Ntilde_L Ntilde_S "
           "n_L n_S c_L c_S Z Z_tilde Z_tilde_LL Z_tilde_LS Z_tilde_SS Z_tilde_SL "
           "contacts_LL contacts_LS contacts_SS alpha_LL alpha_LS alpha_SS alpha_max_LL alpha_max_LS "
           "alpha_max_SS P P_LL P_LS P_SS P_L P_S E_kin E_pot").split()
PHASES = {-1: "unknown", 0: "initial", 1: "compression", 2: "relaxation", 3: "loading", 4: "unloading"}


def candidate_pairs(pos, L, idx_a, idx_b, cutoff):
    """Index pairs (global indices) closer than cutoff between groups a and b (a == b: within a)."""
    if len(idx_a) == 0 or len(idx_b) == 0:
        return np.empty((0, 2), dtype=np.int64)
    ta = cKDTree(pos[idx_a], boxsize=L)
    if idx_a is idx_b:
        p = ta.query_pairs(cutoff, output_type="ndarray")
        return np.column_stack((idx_a[p[:, 0]], idx_a[p[:, 1]])) if len(p) else np.empty((0, 2), dtype=np.int64)
    tb = cKDTree(pos[idx_b], boxsize=L)
    m = ta.sparse_distance_matrix(tb, cutoff, output_type="ndarray")
    if len(m) == 0:
        return np.empty((0, 2), dtype=np.int64)
    return np.column_stack((idx_a[m["i"]], idx_b[m["j"]]))


def contacts(pos, L, radius, large):
    """i < j, alpha > 0, with the minimum-image separation x_i - x_j."""
    il, is_ = np.flatnonzero(large), np.flatnonzero(~large)
    rl = radius[il].max() if len(il) else 0.0
    rs = radius[is_].max() if len(is_) else 0.0
    pairs = [candidate_pairs(pos, L, il, il, 2 * rl), candidate_pairs(pos, L, is_, is_, 2 * rs),
             candidate_pairs(pos, L, il, is_, rl + rs)]
    p = np.concatenate(pairs)
    i, j = np.minimum(p[:, 0], p[:, 1]), np.maximum(p[:, 0], p[:, 1])
    d = pos[i] - pos[j]
    d -= L * np.round(d / L)
    dist = np.sqrt((d * d).sum(axis=1))
    alpha = radius[i] + radius[j] - dist
    keep = alpha > 0
    if np.any(dist[keep] == 0):
        raise SystemExit("identical positions")
    return i[keep], j[keep], alpha[keep], dist[keep], d[keep] / dist[keep, None]


def non_rattlers(n, i, j, k):
    """Iterative removal of particles with fewer than k contacts, until none is left."""
    alive = np.ones(n, dtype=bool)
    while True:
        e = alive[i] & alive[j]
        deg = np.bincount(i[e], minlength=n) + np.bincount(j[e], minlength=n)
        drop = alive & (deg < k)
        if not drop.any():
            return alive
        alive &= ~drop


def frame_row(k, step, t, phase, pos, vel, L, radius, large, kappa, gamma, kk, damping):
    n = len(radius)
    D = 2 * (radius[large].max() if large.any() else radius.max())
    V = float(np.prod(L))
    i, j, alpha, dist, nrm = contacts(pos, L, radius, large)
    keep = non_rattlers(n, i, j, kk)
    ctype = np.where(large[i] & large[j], 0, np.where(large[i] ^ large[j], 1, 2))
    core = keep[i] & keep[j]
    r3 = radius ** 3
    vol = 4.0 / 3.0 * np.pi / V
    NL, NS = int(large.sum()), int((~large).sum())
    NtL, NtS = int((keep & large).sum()), int((keep & ~large).sum())
    deg = np.bincount(i, minlength=n) + np.bincount(j, minlength=n)
    frac = lambda a, b: a / b if b else None
    cnt = [int((ctype == t).sum()) for t in range(3)]
    core_cnt = [int((core & (ctype == t)).sum()) for t in range(3)]
    possible = [NL > 0, NL > 0 and NS > 0, NS > 0]
    fl = kappa * alpha * dist
    P_t = [D * fl[ctype == t].sum() / V / 3.0 for t in range(3)]
    a_mean = [alpha[ctype == t].mean() / D if cnt[t] else None for t in range(3)]
    a_max = [alpha[ctype == t].max() / D if cnt[t] else None for t in range(3)]
    P = sum(P_t)
    p_ls = P_t[1] if possible[1] else 0.0
    ntot = NtL + NtS
    row = {
        "frame": k, "step": step, "time": t, "phase": PHASES.get(phase, "unknown"),
        "phi": vol * r3.sum(), "phi_tilde": vol * r3[keep].sum(),
        "phi_tilde_L": vol * r3[keep & large].sum() if NL else None,
        "phi_tilde_S": vol * r3[keep & ~large].sum() if NS else None,
        "N_L": NL, "N_S": NS, "Ntilde_L": NtL, "Ntilde_S": NtS,
        "n_L": frac(NtL, NL), "n_S": frac(NtS, NS),
        "c_L": frac(int(((deg > 0) & large).sum()), NL), "c_S": frac(int(((deg > 0) & ~large).sum()), NS),
        "Z": 2.0 * len(alpha) / n if n else None,
        "Z_tilde": 2.0 * sum(core_cnt) / ntot if ntot else None,
        "Z_tilde_LL": 2.0 * core_cnt[0] / NtL if NtL else None,
        "Z_tilde_LS": core_cnt[1] / NtL if NtL else None,
        "Z_tilde_SS": 2.0 * core_cnt[2] / NtS if NtS else None,
        "Z_tilde_SL": core_cnt[1] / NtS if NtS else None,
        "contacts_LL": cnt[0], "contacts_LS": cnt[1], "contacts_SS": cnt[2],
        "alpha_LL": a_mean[0], "alpha_LS": a_mean[1], "alpha_SS": a_mean[2],
        "alpha_max_LL": a_max[0], "alpha_max_LS": a_max[1], "alpha_max_SS": a_max[2],
        "P": P, "P_LL": P_t[0] if possible[0] else None, "P_LS": P_t[1] if possible[1] else None,
        "P_SS": P_t[2] if possible[2] else None,
        "P_L": P_t[0] + 0.5 * p_ls if NL else None, "P_S": P_t[2] + 0.5 * p_ls if NS else None,
        "E_kin": (0.5 * (4.0 / 3.0 * np.pi * r3) * (vel * vel).sum(axis=1)).sum() / D ** 5 if vel is not None else None,
        "E_pot": 0.5 * kappa * (alpha * alpha).sum() / D ** 2,
    }
    if damping:
        rate = -((vel[i] - vel[j]) * nrm).sum(axis=1)
        row["P_damp"] = D * (gamma * rate * dist).sum() / V / 3.0
    return row


def fmt(v):
    if v is None:
        return "NA"
    if isinstance(v, str):
        return v
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    return repr(float(v))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("file")
    ap.add_argument("-o", "--output", required=True)
    ap.add_argument("--frames", default=":")
    ap.add_argument("--k", type=int, default=4)
    ap.add_argument("--damping", action="store_true")
    ap.add_argument("--timing")
    a = ap.parse_args()
    with h5py.File(a.file, "r") as f:
        part = f["particles/all"]
        radius = part["radius"][()].astype(float)
        large = part["species"][()] == 0
        params = f["parameters"].attrs if "parameters" in f else {}
        kappa = float(params["kappa_n"]) if "kappa_n" in params else 1.0
        gamma = float(params["gamma_n"]) if "gamma_n" in params else 0.0
        T = part["position/value"].shape[0]
        start, _, rest = a.frames.partition(":")
        stop, _, stride = rest.partition(":")
        frames = range(int(start or 0), min(int(stop or T), T), int(stride or 1))
        has_vel = "velocity" in part
        has_phase = "observables/phase/value" in f
        t0, c0 = time.perf_counter(), time.process_time()
        rows = []
        for k in frames:
            pos = part["position/value"][k].astype(float)
            vel = part["velocity/value"][k].astype(float) if has_vel else None
            L = np.diag(part["box/edges/value"][k]).astype(float)
            pos = np.mod(pos, L)
            pos[pos >= L] = 0.0
            rows.append(frame_row(k, int(part["position/step"][k]), float(part["position/time"][k]),
                                  int(f["observables/phase/value"][k]) if has_phase else -1,
                                  pos, vel, L, radius, large, kappa, gamma, a.k, a.damping))
        elapsed, cpu = time.perf_counter() - t0, time.process_time() - c0
    cols = COLUMNS + (["P_damp"] if a.damping else [])
    with open(a.output, "w") as out:
        out.write("# series_baseline.py (scipy cKDTree + numpy): same columns as jamlines series\n")
        out.write("\t".join(cols) + "\n")
        for r in rows:
            out.write("\t".join(fmt(r[c]) for c in cols) + "\n")
    if a.timing:
        with open(a.timing, "w") as t:
            t.write(f"{elapsed / max(len(rows), 1):.9g} {cpu / max(len(rows), 1):.9g}\n")
    print(f"series_baseline: {len(rows)} frames, {elapsed / max(len(rows), 1) * 1e3:.1f} ms/frame wall, "
          f"{cpu / max(len(rows), 1) * 1e3:.1f} ms/frame CPU", file=sys.stderr)


if __name__ == "__main__":
    main()
