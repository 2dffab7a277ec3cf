#!/usr/bin/python3
"""summarize_run: the headline numbers of one analysed run (main_job.sh's last step).

Reads DIR/transitions.json, DIR/fit_P.json and DIR/modulus.json written by `jamlines
transitions|fit|modulus --json` and prints phi_J, phi~_J, Z~ at jamming, the exponent a and
K at phi_J + 0.01 with their errors, next to the paper's reference values (docs/conventions.md §5).
With the main job's scene, each number also gets the seed-to-seed spread measured at the
same settings (data/accuracy/main_job_spread.tsv, bench/accuracy/main_job_spread.py).
Standard library only, so any python3 runs it."""
import json
import math
import sys
from pathlib import Path

SPREAD = Path(__file__).resolve().parent.parent / "data" / "accuracy" / "main_job_spread.tsv"


def load_spread():
    """{quantity: (sd, n_seeds)} from SPREAD; empty when absent."""
    out = {}
    try:
        lines = [l.rstrip("\n").split("\t") for l in SPREAD.read_text().splitlines() if l and not l.startswith("#")]
    except OSError:
        return out
    head = lines[0]
    for r in lines[1:]:
        row = dict(zip(head, r))
        try:
            sd = float(row["sd"])
            if math.isfinite(sd):
                out[row["quantity"]] = (sd, int(row["n_seeds"]))
        except (KeyError, ValueError):
            pass
    return out


def load(path):
    try:
        return json.loads(Path(path).read_text())
    except (OSError, ValueError) as e:
        sys.exit(f"summarize_run: {path}: {e}")


def value(tr, name):
    v = (tr.get("at_transition") or {}).get(name)
    return v.get("value") if isinstance(v, dict) else None


def fmt(x, spec=".4f"):
    return "NA" if x is None else format(x, spec)


def spread_text(spread, name, spec):
    if name not in spread:
        return ""
    sd, n = spread[name]
    return f" [seed spread sd {format(sd, spec)} over {n} seeds]"


def main():
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    d = Path(args[0] if args else "out/default")
    spread = load_spread() if "--spread" in sys.argv else {}
    tr = load(d / "transitions.json")
    fit = load(d / "fit_P.json")
    mod = load(d / "modulus.json")
    print(f"summary of {d} (unloading branch; docs/conventions.md §5 conventions)")
    for key in ("first", "second"):
        t = tr.get(key)
        if not t:
            verdict = str(tr.get("second_verdict", "")).split("; criterion")[0]
            print(f"  {key} transition: none ({verdict})" if key == "second" else "  no transition")
            continue
        sp = spread if key == "first" else {}
        print(f"  {key} transition: phi_J = {fmt(t['phi_J'])}{spread_text(sp, 'phi_J', '.4f')} "
              f"(peak of dn_{t['species']}/dphi), phi~_J = {fmt(value(t, 'phi_tilde'))}"
              f"{spread_text(sp, 'phi_tilde_J', '.3f')}, Z~ = {fmt(value(t, 'Z_tilde'), '.3f')}"
              f"{spread_text(sp, 'Z_tilde_J', '.2f')} "
              f"(Z~_LL {fmt(value(t, 'Z_tilde_LL'), '.2f')}, Z~_LS {fmt(value(t, 'Z_tilde_LS'), '.2f')}, "
              f"Z~_SS {fmt(value(t, 'Z_tilde_SS'), '.2f')}, Z~_SL {fmt(value(t, 'Z_tilde_SL'), '.2f')})")
    ch = fit.get("chosen") or {}
    c = ch.get("fit") or {}
    u = ch.get("uncertainty") or {}

    def err(name, spec):  # total (stat from the covariance, sys from the fit range)
        e = u.get(name) or {}
        return f"{fmt(e.get('total'), spec)} (stat {fmt(e.get('stat'), spec)}, sys {fmt(e.get('sys'), spec)})"

    print(f"  fit P = P0 (phi - phi_J)^a [{c.get('status', 'no fit')}]: a = {fmt(c.get('a'), '.3f')} +- "
          f"{err('a', '.3f')}{spread_text(spread, 'a', '.3f')}, phi_J = {fmt(c.get('phi_J'))} +- {err('phi_J', '.4f')}, "
          f"P0 = {fmt(c.get('P0'), '.3f')} +- {err('P0', '.3f')}")

    def k_text(p):
        if p.get("status") == "failed":
            return f"{p['name']} failed ({p.get('reason')})"
        return f"{p['name']} = {fmt(p.get('K'), '.3f')} +- {fmt(p.get('error'), '.2g')}"

    for t in mod.get("transitions", []):
        parts = {p["name"]: p for p in t.get("parts", [])}
        sp = spread if t["transition"] == "first" else {}
        line = ", ".join(k_text(parts[n]) + (spread_text(sp, "K", ".3f") if n == "K" else "")
                         for n in ("K", "K_L", "K_S") if n in parts)
        print(f"  {t['transition']} transition: at phi = {fmt(t.get('phi_eval'))} (phi_J + 0.01): {line}")
    print("  paper (N = 6000, full protocol): phi_J^mono ~ 0.64, phi~_J^mono ~ 0.61, Z_iso = 6, "
          "a_mono ~ 1.25, K_mono ~ 0.76 (README, 'The paper's numbers, reproduced')")


if __name__ == "__main__":
    main()
