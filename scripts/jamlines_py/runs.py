"""runs: one run as figures.py sees it: a sweep point or any directory holding run.h5 and/or
series.tsv (or the file itself). Derived files it lacks (trace.tsv, transitions/fit/modulus
JSON) are made once with the jamlines tools into a cache directory, never into the input."""

import hashlib
import json
import os
import re

import numpy as np

from . import pipeline
from .tables import TableError, read_table
from .tools import ToolError, read_json


class Missing(Exception):
    """A run lacks what a figure needs; str() says what and why."""


def _h5_params(h5):
    try:
        import h5py

        with h5py.File(h5, "r") as f:
            if "parameters" not in f:
                return {}
            out = {}
            for k, v in f["parameters"].attrs.items():
                if isinstance(v, bytes):
                    v = v.decode()
                elif hasattr(v, "item"):
                    v = v.item()
                out[k] = v
            return out
    except (OSError, ImportError):
        return {}


class Run:
    def __init__(self, src, tools, cache_root, threads=1):
        self.src = os.path.abspath(src)
        self.tools = tools
        src_dir = self.src if os.path.isdir(self.src) else os.path.dirname(self.src)
        h5 = series = None
        if os.path.isdir(self.src):
            cand = os.path.join(self.src, "run.h5")
            if not os.path.exists(cand):
                h5s = sorted(x for x in os.listdir(self.src) if x.endswith(".h5"))
                cand = os.path.join(self.src, h5s[0]) if len(h5s) == 1 else None
            h5 = cand if cand and os.path.exists(cand) else None
            s = os.path.join(self.src, "series.tsv")
            series = s if os.path.exists(s) else None
        elif self.src.endswith(".tsv"):
            series = self.src
        elif os.path.exists(self.src):
            h5 = self.src
        else:
            raise Missing(f"{src}: no such file or directory")
        if h5 is None and series is None:
            raise Missing(f"{src}: holds neither run.h5 (or one *.h5) nor series.tsv")
        tag = hashlib.sha1(self.src.encode()).hexdigest()[:8]
        base = os.path.basename(os.path.normpath(src_dir if os.path.isdir(self.src) else self.src))
        self.cache = os.path.join(cache_root, f"{re.sub(r'[^A-Za-z0-9_.-]', '_', base)}-{tag}")
        files = pipeline.RunFiles(self.cache, h5=h5, series=series or os.path.join(self.cache, "series.tsv"))
        # Prefer what an input directory already holds (a sweep point has everything); a file
        # given by itself is analysed afresh, whatever lies next to it.
        if os.path.isdir(self.src):
            for attr, name in (("trace", "trace.tsv"), ("transitions", "transitions.json"),
                               ("modulus", "modulus.json")):
                p = os.path.join(src_dir, name)
                if os.path.exists(p):
                    setattr(files, attr, p)
            for q in pipeline.FIT_QUANTITIES:
                p = os.path.join(src_dir, f"fit_{q}.json")
                if os.path.exists(p):
                    files.fit_paths[q] = p
        self.files = files
        self.threads = threads
        self._cache = {}
        # Parameters: point.json, else the H5MD /parameters, else the series.tsv comments.
        info = {}
        pj = os.path.join(src_dir, "point.json")
        if os.path.isdir(self.src) and os.path.exists(pj):
            try:
                info = read_json(pj)
            except ToolError:
                info = {}
        if h5:
            hp = _h5_params(h5)
            info.setdefault("delta", hp.get("delta"))
            info.setdefault("seed", hp.get("seed"))
            info.setdefault("n", hp.get("n"))
        self.info = info
        self.delta = info.get("delta")
        self.seed = info.get("seed")
        self.name = base if os.path.isdir(self.src) else os.path.splitext(base)[0]

    # --- derived data, made on first use -------------------------------------------------
    def _ensure(self, what, fn):
        if what in self._cache:
            v = self._cache[what]
            if isinstance(v, Missing):
                raise v
            return v
        try:
            os.makedirs(self.cache, exist_ok=True)
            v = fn()
        except (pipeline.StageError, ToolError, TableError, OSError, ValueError, KeyError) as e:
            v = Missing(f"{self.name}: {e}")
        try:
            os.rmdir(self.cache)  # only if nothing had to be derived (a complete sweep point)
        except OSError:
            pass
        self._cache[what] = v
        if isinstance(v, Missing):
            raise v
        return v

    @property
    def series(self):
        def load():
            pipeline.make_series(self.files, self.tools, self.threads)
            t = read_table(self.files.series)
            for c in ("phase", "phi", "N_L", "N_S"):
                t[c]
            return t

        t = self._ensure("series", load)
        if self.delta is None:
            d = t.comment_value(r"delta = ([0-9.eE+-]+)")
            self.delta = float(d) if d else None
        return t

    @property
    def counts(self):
        t = self.series
        return int(t["N_L"][0]), int(t["N_S"][0])

    @property
    def x_s(self):
        n_l, n_s = self.counts
        if self.delta is None:
            return None
        d3 = self.delta ** 3
        return n_s * d3 / (n_l + n_s * d3) if n_l + n_s * d3 > 0 else None

    @property
    def trace(self):
        def load():
            pipeline.make_trace(self.files)
            return read_table(self.files.trace)

        return self._ensure("trace", load)

    @property
    def transitions(self):
        def load():
            self.series
            pipeline.make_transitions(self.files, self.tools)
            return read_json(self.files.transitions)

        return self._ensure("transitions", load)

    def fit(self, q):
        def load():
            self.series
            pipeline.make_fit(self.files, self.tools, q)
            d = read_json(self.files.fit(q))
            if d.get("status") == "absent":
                raise pipeline.StageError(f"fit {q}: {d.get('message', 'no such part')}")
            return d

        return self._ensure(f"fit_{q}", load)

    @property
    def modulus(self):
        def load():
            self.series
            pipeline.make_modulus(self.files, self.tools)
            d = read_json(self.files.modulus)
            if not any("phi" in t for t in d.get("transitions", [])):
                raise pipeline.StageError(f"{self.files.modulus}: made without --curve (no K(phi) curves): delete "
                                          "it to recompute")
            return d

        return self._ensure("modulus", load)

    # --- conveniences ----------------------------------------------------------------------
    def branch(self, phase="unloading"):
        """Row indices of a branch, phi ascending."""
        t = self.series
        idx = np.array([i for i, p in enumerate(t["phase"]) if p == phase], dtype=int)
        if idx.size == 0:
            raise Missing(f"{self.name}: no {phase} frames in {self.files.series}")
        return idx[np.argsort(t["phi"][idx], kind="stable")]

    def phi_j(self, which):
        """phi_J of the first/second transition, or None."""
        try:
            t = self.transitions.get(which)
        except Missing:
            return None
        return t.get("phi_J") if t else None

    def transition_time(self, which):
        t = self.transitions.get(which)
        return t.get("time") if t else None

    @property
    def label(self):
        try:
            xs = self.x_s
        except Missing:
            xs = None
        parts = []
        if self.delta is not None:
            parts.append(f"δ = {self.delta:g}")
        if xs is not None:
            parts.append(f"$X_S$ = {xs:.2f}")
        s = ", ".join(parts) if parts else self.name
        return s

    def key(self):
        return self.name

    def describe(self):
        return json.dumps({"src": self.src, "delta": self.delta, "seed": self.seed})
