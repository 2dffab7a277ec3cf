#!/usr/bin/python3
"""test_lammps_deck: jamlines-produce --lammps-deck end to end.

On N = 500, delta = 0.41, X_S = 0.3 and a short protocol: writes the deck, runs it under
`lmp -in` and under `mpirun -np 2 lmp -in`, reads each run's unloading dump with `jamlines
series` and `jamlines transitions --phase all`, and compares the first transition's phi_J
with jamlines-produce's run of the same scene, start and protocol (within PHI_J_TOL).
Exit 77 (skipped) when lmp is not installed; the mpirun leg is skipped when mpirun is not.

Usage: test_lammps_deck.py BIN_DIR [--keep DIR]
Standard library only.
"""
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time

# The scene and protocol; the protocol is short enough for a test (~1 min in all).
SCENE = ["--n", "500", "--delta", "0.41", "--xs", "0.3", "--seed", "1"]
PROTOCOL = ["--time-scale", "0.05", "--dt-factor", "10", "--loading-fraction", "0.1", "--dphi", "0.002"]
PHI_J_TOL = 0.01


def fail(msg):
    print(f"test_lammps_deck: FAIL: {msg}", file=sys.stderr)
    sys.exit(1)


def run(cmd, cwd=None, env=None, timeout=600):
    t0 = time.monotonic()
    p = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)
    if p.returncode != 0:
        fail(f"{' '.join(cmd)} exited {p.returncode}: {(p.stderr or p.stdout).strip()[-2000:]}")
    return p, time.monotonic() - t0


def first_phi_j(jamlines, source, extra):
    p, _ = run([jamlines, "transitions", source, "--json"] + extra)
    first = json.loads(p.stdout).get("first")
    if not first or first.get("phi_J") is None:
        fail(f"{source}: no first transition in jamlines transitions --json")
    return float(first["phi_J"])


def lammps_phi_j(jamlines, deck, work, launcher, env):
    """Runs a copy of the deck in `work` and returns phi_J of its unloading dump."""
    shutil.copytree(deck, work)
    _, secs = run(launcher + ["lmp", "-in", "in.jamlines", "-log", "log.lammps", "-screen", "none"], cwd=work, env=env)
    dump = os.path.join(work, "unloading.lammpstrj")
    series = os.path.join(work, "unloading.tsv")
    run([jamlines, "series", dump, "-o", series, "--quiet"])
    return first_phi_j(jamlines, series, ["--phase", "all"]), secs


def main():
    if len(sys.argv) < 2:
        fail("usage: test_lammps_deck.py BIN_DIR [--keep DIR]")
    bin_dir = sys.argv[1]
    produce = os.path.join(bin_dir, "jamlines-produce")
    jamlines = os.path.join(bin_dir, "jamlines")
    if shutil.which("lmp") is None:
        print("test_lammps_deck: lmp not installed: skipped")
        return 77
    keep = sys.argv[sys.argv.index("--keep") + 1] if "--keep" in sys.argv else None
    tmp = keep or tempfile.mkdtemp(prefix="jamlines-lammps-deck-")
    os.makedirs(tmp, exist_ok=True)
    try:
        deck = os.path.join(tmp, "deck")
        run([produce] + SCENE + PROTOCOL + ["--lammps-deck", deck, "--force"])
        for f in ("in.jamlines", "start.data", "loading.steps", "unloading.steps"):
            if not os.path.isfile(os.path.join(deck, f)):
                fail(f"--lammps-deck wrote no {f}")
        # Refuses to overwrite a deck without --force, in one line naming the flag.
        p = subprocess.run([produce] + SCENE + PROTOCOL + ["--lammps-deck", deck], capture_output=True, text=True)
        if p.returncode == 0 or "--lammps-deck" not in p.stderr:
            fail(f"an existing deck was not refused: {p.stderr.strip()}")

        h5 = os.path.join(tmp, "produce.h5")
        _, t_produce = run([produce] + SCENE + PROTOCOL + ["-o", h5, "--force", "--quiet"])
        phi_produce = first_phi_j(jamlines, h5, [])
        results = [("jamlines-produce", phi_produce, t_produce)]

        env = dict(os.environ, OMP_NUM_THREADS="1")
        phi, secs = lammps_phi_j(jamlines, deck, os.path.join(tmp, "serial"), [], env)
        results.append(("lmp serial", phi, secs))
        if shutil.which("mpirun"):
            env_mpi = dict(env, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
                           OMPI_MCA_rmaps_base_oversubscribe="1")
            phi, secs = lammps_phi_j(jamlines, deck, os.path.join(tmp, "mpi2"), ["mpirun", "-np", "2"], env_mpi)
            results.append(("lmp mpirun -np 2", phi, secs))
        else:
            print("test_lammps_deck: mpirun not installed: the 2-rank run skipped")

        for name, phi, secs in results:
            print(f"test_lammps_deck: {name}: phi_J = {phi:.5f} ({secs:.1f} s)")
        for name, phi, _ in results[1:]:
            if abs(phi - phi_produce) > PHI_J_TOL:
                fail(f"{name}: phi_J {phi:.5f} differs from jamlines-produce's {phi_produce:.5f} by more than {PHI_J_TOL}")
        print("test_lammps_deck: OK")
        return 0
    finally:
        if not keep:
            shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
