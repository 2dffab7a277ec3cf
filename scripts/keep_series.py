#!/usr/bin/python3
"""keep_series.py: copy the series.tsv of finished sweep points into a data folder, each
with a header line that says how it was made (the producer's command and the commit of
the tools that ran it), so that tests and tables can use them without the H5MD files.

    keep_series.py SWEEP_DIR DEST_DIR --commit REV

A point is copied as DEST_DIR/<point directory name>.tsv once its series.tsv exists; an
existing copy is left alone (it is the same run). Prints one line per file copied.
"""

import argparse
import os
import sys


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("sweep_dir")
    ap.add_argument("dest_dir")
    ap.add_argument("--commit", required=True, help="commit of the jamlines tools that made the runs")
    a = ap.parse_args()
    os.makedirs(a.dest_dir, exist_ok=True)
    for name in sorted(os.listdir(a.sweep_dir)):
        point = os.path.join(a.sweep_dir, name)
        src, done = os.path.join(point, "series.tsv"), os.path.join(point, "produce.done")
        dest = os.path.join(a.dest_dir, name + ".tsv")
        if not (os.path.isfile(src) and os.path.isfile(done)) or os.path.exists(dest):
            continue
        with open(done) as f:
            command = " ".join(f.read().split())
        with open(src) as f:
            body = f.read()
        tmp = dest + ".tmp"
        with open(tmp, "w") as out:
            out.write(f"# produced by: {command} (jamlines at commit {a.commit}); then jamlines series run.h5\n")
            out.write(body)
        os.replace(tmp, dest)
        print(dest)
    return 0


if __name__ == "__main__":
    sys.exit(main())
