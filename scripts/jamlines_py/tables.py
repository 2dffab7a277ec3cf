"""tables: read series.tsv / sweep.tsv (commented TSV, columns by name, NA = missing) and write
the commented TSV tables of the sweep and of every figure."""

import math
import os
import re

import numpy as np


class TableError(Exception):
    """A malformed table; the message names file and line."""


class Table:
    """A commented TSV: '#' comment lines, one header row, then rows. Numbers become float
    arrays (NA -> nan); columns that are not numbers (phase, status, ...) stay strings."""

    def __init__(self, path, comments, names, columns):
        self.path = path
        self.comments = comments
        self.names = names
        self._cols = columns

    def __len__(self):
        return len(next(iter(self._cols.values()))) if self._cols else 0

    def has(self, name):
        return name in self._cols

    def __getitem__(self, name):
        if name not in self._cols:
            raise TableError(f"{self.path}: no column '{name}' (columns: {' '.join(self.names)})")
        return self._cols[name]

    def get(self, name, default=None):
        return self._cols.get(name, default)

    def rows_where(self, name, value):
        col = self[name]
        return np.array([i for i, v in enumerate(col) if v == value], dtype=int)

    def comment_value(self, pattern):
        """First match of a regular expression over the comment lines (group 1), or None."""
        rx = re.compile(pattern)
        for c in self.comments:
            m = rx.search(c)
            if m:
                return m.group(1)
        return None


def _to_float(s):
    if s in ("NA", "", "nan", "NaN"):
        return math.nan
    return float(s)


def read_table(path):
    """Reads a commented TSV table (series.tsv, sweep.tsv, a figure table)."""
    comments, names, rows = [], None, []
    try:
        with open(path, encoding="utf-8") as f:
            for lineno, line in enumerate(f, 1):
                line = line.rstrip("\r\n")
                if line.startswith("#"):
                    if names is None:
                        comments.append(line[1:].strip())
                    continue
                if not line.strip():
                    continue
                fields = line.split("\t")
                if names is None:
                    names = [x.strip() for x in fields]
                    if len(set(names)) != len(names):
                        raise TableError(f"{path}: line {lineno}: repeated column names in the header")
                    continue
                if len(fields) != len(names):
                    raise TableError(f"{path}: line {lineno}: {len(fields)} fields, the header has {len(names)}"
                                     " (truncated file?)")
                rows.append(fields)
    except OSError as e:
        raise TableError(f"{path}: cannot read: {e.strerror}") from None
    except UnicodeDecodeError:
        raise TableError(f"{path}: not a text table") from None
    if names is None:
        raise TableError(f"{path}: no header row")
    columns = {}
    for j, name in enumerate(names):
        raw = [r[j].strip() for r in rows]
        try:
            columns[name] = np.array([_to_float(x) for x in raw], dtype=float)
        except ValueError:
            columns[name] = raw
    return Table(path, comments, names, columns)


def fmt_value(v, digits=10):
    """A cell: NA for None / nan / inf, integers as such, floats with `digits` significant digits."""
    if v is None:
        return "NA"
    if isinstance(v, (bool, np.bool_)):
        return "1" if v else "0"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        return f"{float(v):.{digits}g}" if math.isfinite(v) else "NA"
    s = str(v)
    return s.replace("\t", " ").replace("\n", " ") if s else "NA"


def write_table(path, title, columns, rows, notes=(), digits=10):
    """Writes a commented TSV atomically: '# title', '# note' lines, '# name: meaning [unit]'
    per column, then the header row and the rows. columns: (name, unit, meaning) triples."""
    tmp = f"{path}.tmp{os.getpid()}"
    try:
        _write_rows(tmp, path, title, columns, rows, notes, digits)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


def _write_rows(tmp, path, title, columns, rows, notes, digits):
    with open(tmp, "w", encoding="utf-8") as f:
        f.write(f"# {title}\n")
        for n in notes:
            f.write(f"# {n}\n")
        f.write("# columns (name: meaning [unit]):\n")
        for name, unit, meaning in columns:
            f.write(f"#   {name}: {meaning} [{unit}]\n")
        f.write("\t".join(c[0] for c in columns) + "\n")
        for r in rows:
            if len(r) != len(columns):
                raise ValueError(f"{path}: row of {len(r)} values for {len(columns)} columns")
            f.write("\t".join(fmt_value(v, digits) for v in r) + "\n")
