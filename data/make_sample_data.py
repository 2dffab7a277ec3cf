#!/usr/bin/python3
"""make_sample_data: writes data/sample.data, the MercuryDPM .data sample, from data/sample.lammpstrj.

MercuryDPM is not packaged for Debian, so the sample is the LAMMPS sample (same particles,
same frames) written in MercuryDPM's 3D xballs format (DPMBase::outputXBallsData): per frame
a header `N t xmin ymin zmin xmax ymax zmax`, then per particle
`x y z vx vy vz r ax ay az wx wy wz info` (no rotation in the sample: angles and angular
velocities 0; info = LAMMPS atom type - 1, as MercuryDPM writes the species index).
Particles are written in atom-id order, as MercuryDPM keeps a fixed particle order.
Numbers are written with Python's shortest round-trip repr, so each value is the same
double as in the dump: both samples read to identical frames (tests/formats/test_cross_format).
Usage: /usr/bin/python3 data/make_sample_data.py   (from the repository root or data/)
"""
import os

here = os.path.dirname(os.path.abspath(__file__))
src = os.path.join(here, "sample.lammpstrj")
dst = os.path.join(here, "sample.data")


def frames(path):
    with open(path) as f:
        lines = f.read().split("\n")
    i = 0
    while i < len(lines):
        if not lines[i].strip():
            i += 1
            continue
        time = None
        while lines[i] != "ITEM: ATOMS" and not lines[i].startswith("ITEM: ATOMS "):
            item = lines[i][len("ITEM: "):]
            if item == "TIME":
                time = float(lines[i + 1]); i += 2
            elif item in ("TIMESTEP", "UNITS"):
                i += 2
            elif item == "NUMBER OF ATOMS":
                n = int(lines[i + 1]); i += 2
            elif item.startswith("BOX BOUNDS"):
                bounds = [tuple(map(float, lines[i + 1 + a].split())) for a in range(3)]
                i += 4
            else:
                raise ValueError("unexpected item " + item)
        cols = lines[i].split()[2:]
        rows = [dict(zip(cols, lines[i + 1 + j].split())) for j in range(n)]
        i += 1 + n
        rows.sort(key=lambda r: int(r["id"]))
        yield time, bounds, rows


out = []
for time, bounds, rows in frames(src):
    lo = [b[0] for b in bounds]
    hi = [b[1] for b in bounds]
    out.append(" ".join([str(len(rows)), repr(time)] + [repr(v) for v in lo + hi]))
    for r in rows:
        vals = [float(r[c]) for c in ("x", "y", "z", "vx", "vy", "vz", "radius")]
        out.append(" ".join(repr(v) for v in vals) + " 0 0 0 0 0 0 " + str(int(r["type"]) - 1))
with open(dst, "w") as f:
    f.write("\n".join(out) + "\n")
