#!/usr/bin/python3
"""bench_util: arithmetic and log parsing for bench/producer/run_bench.sh.

Subcommands (each prints one line of tab-separated key=value pairs, or a table):
  scene N DELTA XS [DT_FACTOR GAMMA_N]   counts, dt and the paper's (phi0, phimax), docs/conventions.md §1-§2
  lammps LOGFILE                          timing of the LAST run in a LAMMPS log
  produce ERRFILE                         steps, frames and list builds from jamlines-produce's "done:" line
  rss TIMEFILE                            peak resident memory from /usr/bin/time -v
  best FILE KEY                           of several key=value lines, the one with the largest KEY
  cpustat                                 busy and total CPU seconds of the machine so far (/proc/stat)
  foreign STAT0 STAT1 TIMEFILE            cores used by OTHER processes between two cpustat
                                          lines, given the measured process's /usr/bin/time -v file
  quiet MAX_BUSY MAX_WAIT                 waits (up to MAX_WAIT s) until other processes use less
                                          than MAX_BUSY cores over 3 s; prints the last reading
  table RESULTS.tsv                       the benchmark table (Markdown) from collected rows
Standard library only, so it runs under any python3.
"""
import math
import re
import sys


def scene(n, delta, xs, dt_factor=50.0, gamma_n=0.0136):
    """Counts as producer/scene.cpp rounds them, and dt = t_c / dt_factor (docs/conventions.md §2)."""
    d3 = delta ** 3
    f_large = (1.0 - xs) * d3 / ((1.0 - xs) * d3 + xs)
    n_large = int(math.floor(f_large * n + 0.5))  # llround for positive values
    n_small = n - n_large
    m_large = math.pi / 6.0
    m_small = m_large * d3

    def t_c(mi, mj):
        m = mi * mj / (mi + mj)
        return math.pi / math.sqrt(1.0 / m - (gamma_n / (2.0 * m)) ** 2)

    if n_small >= 2:
        tc = t_c(m_small, m_small)
    elif n_small >= 1 and n_large >= 1:
        tc = t_c(m_large, m_small)
    else:
        tc = t_c(m_large, m_large)
    x_real = n_small * d3 / (n_large + n_small * d3)
    phi0, phimax = (0.60, 0.82) if delta >= 0.41 else (0.70, 0.95)
    return dict(n_large=n_large, n_small=n_small, x_s=x_real, dt=tc / dt_factor, t_c=tc,
                phi0=phi0, phimax=phimax)


def parse_lammps(path):
    """Loop time, steps, atoms, procs, neighbour builds and the section breakdown of the
    last run in a LAMMPS log (the timed stage of in.scene)."""
    with open(path, encoding="utf-8", errors="replace") as f:
        text = f.read()
    loops = list(re.finditer(r"Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms",
                             text))
    if not loops:
        raise SystemExit(f"{path}: no 'Loop time' line (LAMMPS failed? see the log)")
    last = loops[-1]
    seconds, procs, steps, atoms = float(last.group(1)), int(last.group(2)), int(last.group(3)), int(last.group(4))
    tail = text[last.end():]
    out = dict(seconds=seconds, procs=procs, steps=steps, atoms=atoms,
               psps=atoms * steps / seconds if seconds > 0 else float("nan"))
    for sec in ("Pair", "Neigh", "Comm", "Modify", "Other"):
        m = re.search(rf"^{sec}\s*\|.*?\|\s*([0-9.]+)\s*$", tail, re.M)
        if m:
            out[f"pct_{sec.lower()}"] = float(m.group(1))
    m = re.search(r"Neighbor list builds = (\d+)", tail)
    if m:
        out["builds"] = int(m.group(1))
    m = re.search(r"Dangerous builds = (\d+)", tail)
    if m:
        out["dangerous"] = int(m.group(1))
    m = re.search(r"Ave neighs/atom = ([0-9.]+)", tail)
    if m:
        out["neighs_per_atom"] = float(m.group(1))
    m = re.search(r"BENCH phi_end ([0-9.eE+-]+)", tail)
    if m:
        out["phi_end"] = float(m.group(1))
    return out


def parse_produce(path):
    """The summary line jamlines-produce prints on stderr at the end of a run."""
    with open(path, encoding="utf-8", errors="replace") as f:
        text = f.read()
    m = re.search(r"done: (\d+) steps, (\d+) frames, (\d+) neighbour-list builds, .*?, ([0-9.eE+-]+) particle-steps/s",
                  text)
    if not m:
        raise SystemExit(f"{path}: no 'done:' line from jamlines-produce (run without --quiet?)")
    return dict(steps=int(m.group(1)), frames=int(m.group(2)), builds=int(m.group(3)), psps_whole=float(m.group(4)))


def parse_rss(path):
    with open(path, encoding="utf-8", errors="replace") as f:
        m = re.search(r"Maximum resident set size \(kbytes\): (\d+)", f.read())
    if not m:
        raise SystemExit(f"{path}: no 'Maximum resident set size' (is /usr/bin/time GNU time?)")
    return dict(rss_mb=int(m.group(1)) / 1024.0)


def best_line(path, key):
    """Prints the key=value line of `path` whose `key` is largest (repeated measurements)."""
    best, best_v = None, -math.inf
    with open(path, encoding="utf-8") as f:
        for line in f:
            for item in line.rstrip("\n").split("\t"):
                if item.startswith(key + "="):
                    v = float(item.split("=", 1)[1])
                    if v > best_v:
                        best, best_v = line.rstrip("\n"), v
    if best is None:
        raise SystemExit(f"{path}: no line with {key}=")
    print(best)


def cpustat():
    """Cumulative busy and total CPU time of the machine, seconds (all cores)."""
    import os
    with open("/proc/stat", encoding="ascii") as f:
        fields = [int(v) for v in f.readline().split()[1:9]]
    hz = os.sysconf("SC_CLK_TCK")
    idle = fields[3] + fields[4]
    return dict(busy=(sum(fields) - idle) / hz, total=sum(fields) / hz)


def parse_kv(text):
    return {k: float(v) for k, v in (item.split("=", 1) for item in text.strip().split("\t"))}


def foreign(stat0, stat1, timefile):
    """Cores used by other processes while the measured one ran: (machine busy - own CPU) / wall."""
    a, b = parse_kv(stat0), parse_kv(stat1)
    with open(timefile, encoding="utf-8", errors="replace") as f:
        text = f.read()
    user = float(re.search(r"User time \(seconds\): ([0-9.]+)", text).group(1))
    system = float(re.search(r"System time \(seconds\): ([0-9.]+)", text).group(1))
    m = re.search(r"Elapsed \(wall clock\) time \(h:mm:ss or m:ss\): ([0-9:.]+)", text).group(1)
    wall = 0.0
    for part in m.split(":"):
        wall = wall * 60.0 + float(part)
    ncpu = (b["total"] - a["total"]) / max(wall, 1e-9)
    other = (b["busy"] - a["busy"] - user - system) / max(wall, 1e-9)
    return dict(foreign_cores=max(0.0, other), cores=ncpu, own_cpu=user + system, wall=wall)


def wait_quiet(max_busy, max_wait):
    """Polls 3-s windows until the machine's busy cores (nobody of ours runs now) < max_busy."""
    import time
    t0 = time.monotonic()
    while True:
        a = cpustat()
        time.sleep(3.0)
        b = cpustat()
        busy = (b["busy"] - a["busy"]) / 3.0
        if busy < max_busy or time.monotonic() - t0 > max_wait:
            return dict(busy_cores=busy, waited=time.monotonic() - t0)


def fmt_kv(d):
    return "\t".join(f"{k}={v!r}" if isinstance(v, float) else f"{k}={v}" for k, v in d.items())


def read_rows(path):
    """RESULTS.tsv: one row per measurement: point code threads psps rss_mb [note]."""
    rows = []
    with open(path, encoding="utf-8") as f:
        for line in f:
            if not line.strip() or line.startswith("#"):
                continue
            parts = line.rstrip("\n").split("\t")
            rows.append(dict(point=parts[0], code=parts[1], threads=int(parts[2]),
                             psps=float(parts[3]), rss_mb=float(parts[4]) if parts[4] != "NA" else float("nan"),
                             note=parts[5] if len(parts) > 5 else ""))
    return rows


def table(path):
    rows = read_rows(path)
    points = []
    for r in rows:
        if r["point"] not in points:
            points.append(r["point"])

    def get(point, code, threads):
        """The fastest row of (point, code, threads): LAMMPS has one row per skin."""
        cands = [r for r in rows if r["point"] == point and r["code"] == code and r["threads"] == threads]
        return max(cands, key=lambda r: r["psps"]) if cands else None

    def m(x):  # million particle-steps per second
        return "NA" if x is None or not math.isfinite(x) else f"{x / 1e6:.2f}"

    def ratio(a, b, digits=2):
        if a is None or b is None or not (math.isfinite(a) and math.isfinite(b)) or b == 0:
            return "NA"
        return f"{a / b:.{digits}f}"

    def ps(r):
        return None if r is None else r["psps"]

    def mb(x):
        return "NA" if not math.isfinite(x) else f"{x:.0f}"

    # Cost per particle-step relative to the delta = 0.73 point.
    ref = None
    for p in points:
        if p.startswith("0.73:"):
            ref = ps(get(p, "jamlines", 1))
            break

    def per_cpu(point):
        """The rows pinned to each CPU (run_bench.sh: code jamlines-cpuC), by CPU."""
        found = {}
        for r in rows:
            if r["point"] == point and r["code"].startswith("jamlines-cpu") and r["threads"] == 1:
                c = int(r["code"][len("jamlines-cpu"):])
                if c not in found or r["psps"] > found[c]["psps"]:
                    found[c] = r
        return [found[c] for c in sorted(found)]

    def pair_sum(r):
        """The summed speed of the runs at once (the note lists each: 'cpu0 X cpu1 Y')."""
        if r is None or not r["note"]:
            return None
        speeds = [float(v) for v in re.findall(r"cpu\d+ ([0-9.]+)", r["note"])]
        return 1e6 * sum(speeds) if speeds else None

    head = ["delta", "X_S", "jamlines 1T", "1T per CPU", "1T on each CPU at once", "sum at once", "fastest 1T",
            "LAMMPS 1p (best)", "ratio 1T", "LAMMPS 2 ranks", "floor 1T", "Dynamics::step 1T", "full/floor 1T", "cost vs 0.73",
            "RSS jamlines MB", "RSS LAMMPS MB", "others (cores)"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    notes = []
    for p in points:
        delta, xs = p.split(":")
        j1 = get(p, "jamlines", 1)
        lb, lm = get(p, "lammps-bin", 1), get(p, "lammps-multi", 1)
        cands = [r for r in (lb, lm) if r is not None]
        lbest = max(cands, key=lambda r: r["psps"]) if cands else None
        l2 = get(p, "lammps-mpi", 2)
        f1, d1 = get(p, "floor", 1), get(p, "dynamics", 1)
        cost = ratio(ref, ps(j1)) if ref is not None else "NA"
        rss_j = max([r["rss_mb"] for r in [j1] + per_cpu(p) if r is not None], default=float("nan"))
        rss_l = max([r["rss_mb"] for r in (lb, lm) if r is not None], default=float("nan"))
        best = "NA" if lbest is None else f"{m(ps(lbest))} ({lbest['code'].split('-')[1]})"
        oth = get(p, "others", 0)
        cpus = per_cpu(p)
        once = get(p, "jamlines-at-once", 1)
        ones = [x for x in [ps(j1)] + [ps(r) for r in cpus] if x is not None]
        fastest1 = max(ones) if ones else None
        cells = [delta, xs, m(ps(j1)), " / ".join(m(ps(r)) for r in cpus) if cpus else "NA", m(ps(once)),
                 m(pair_sum(once)), m(fastest1), best, ratio(ps(j1), ps(lbest)), m(ps(l2)), m(ps(f1)), m(ps(d1)), ratio(ps(f1), ps(j1)), cost, mb(rss_j), mb(rss_l),
                 "NA" if oth is None else f"{oth['psps']:.2f}"]
        lines.append("| " + " | ".join(cells) + " |")
        for r in rows:
            if r["point"] == p and r["note"] and r["code"] not in ("dynamics", "others"):
                notes.append(f"{delta}/{xs} {r['code']} {r['threads']}T {m(r['psps'])}: {r['note']}")
    print("\n".join(lines))
    print()
    print("Million particle-steps per second over the timed loading/unloading cycle; jamlines-produce runs "
          "one thread. ratio 1T = jamlines / LAMMPS (best neighbour style and skin on 1 process); LAMMPS 2 "
          "ranks = 2 MPI ranks with that setting. 1T per CPU = jamlines-produce pinned to CPU 0, 1, ... "
          "(taskset), one at a time; 1T on each CPU at once = the slower of such runs started on every CPU at "
          "the same time, as a sweep runs one point per core; sum at once = their summed speed, the machine's "
          "throughput in a sweep. fastest 1T = the fastest run alone of the point, unpinned or pinned (on a "
          "host that slows one vCPU, the unpinned run may have met the slower one). floor = the producer's "
          "force loop over a fixed list of touching pairs plus integration; Dynamics::step = the library step "
          "(neighbour list, rebuild test) without protocol or output; full/floor = floor speed / "
          "jamlines-produce speed. cost vs 0.73 = time per particle-step relative to delta = 0.73. RSS = peak "
          "resident memory (/usr/bin/time -v). others = the largest number of cores other processes used "
          "during one of the point's measurements (/proc/stat minus the measured process's own CPU time): "
          "above ~0.2 the figures are not trustworthy.")
    if notes:
        print()
        for n in notes:
            print("- " + n)


def main(argv):
    if len(argv) < 2:
        raise SystemExit(__doc__)
    cmd = argv[1]
    if cmd == "scene":
        n, delta, xs = int(argv[2]), float(argv[3]), float(argv[4])
        dt_factor = float(argv[5]) if len(argv) > 5 else 50.0
        gamma_n = float(argv[6]) if len(argv) > 6 else 0.0136
        print(fmt_kv(scene(n, delta, xs, dt_factor, gamma_n)))
    elif cmd == "lammps":
        print(fmt_kv(parse_lammps(argv[2])))
    elif cmd == "produce":
        print(fmt_kv(parse_produce(argv[2])))
    elif cmd == "cpustat":
        print(fmt_kv(cpustat()))
    elif cmd == "foreign":
        print(fmt_kv(foreign(argv[2], argv[3], argv[4])))
    elif cmd == "quiet":
        print(fmt_kv(wait_quiet(float(argv[2]), float(argv[3]))))
    elif cmd == "best":
        best_line(argv[2], argv[3])
    elif cmd == "rss":
        print(fmt_kv(parse_rss(argv[2])))
    elif cmd == "table":
        table(argv[2])
    else:
        raise SystemExit(f"bench_util: unknown subcommand '{cmd}'\n{__doc__}")


if __name__ == "__main__":
    main(sys.argv)
