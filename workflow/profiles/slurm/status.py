#!/usr/bin/python3
"""status.py JOBID: success, running or failed (Snakemake 7's --cluster-status of
workflow/profiles/slurm), from `scontrol show job` (which needs no slurmdbd, and keeps a finished
job for MinJobAge seconds, 300 by default), else from `sacct` (where accounting exists)."""

import subprocess
import sys

RUNNING = {"PENDING", "CONFIGURING", "RUNNING", "COMPLETING", "SUSPENDED", "REQUEUED", "REQUEUE_FED",
           "REQUEUE_HOLD", "RESIZING", "STAGE_OUT", "SIGNALING", "RESV_DEL_HOLD", "SPECIAL_EXIT"}
FAILED = {"FAILED", "CANCELLED", "TIMEOUT", "NODE_FAIL", "OUT_OF_MEMORY", "BOOT_FAIL", "DEADLINE", "PREEMPTED",
          "REVOKED"}


def verdict(state):
    state = state.split()[0].rstrip("+") if state.strip() else ""
    if state == "COMPLETED":
        return "success"
    if state in RUNNING:
        return "running"
    if state in FAILED:
        return "failed"
    return None


def scontrol(jobid):
    """(state or None, transient): transient is True when the controller did not answer."""
    try:
        p = subprocess.run(["scontrol", "show", "job", "-o", jobid], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                           text=True, timeout=60)
    except (OSError, subprocess.TimeoutExpired):
        return None, True
    if p.returncode != 0:
        return None, "Invalid job id" not in p.stderr
    for field in p.stdout.split():
        if field.startswith("JobState="):
            return field.split("=", 1)[1], False
    return None, False


def sacct(jobid):
    try:
        p = subprocess.run(["sacct", "-j", jobid, "-X", "-n", "-P", "-o", "State"], stdout=subprocess.PIPE,
                           stderr=subprocess.PIPE, text=True, timeout=60)
    except (OSError, subprocess.TimeoutExpired):
        return None
    lines = [x.strip() for x in p.stdout.splitlines() if x.strip()]
    return lines[0] if p.returncode == 0 and lines else None


def main():
    if len(sys.argv) != 2:
        print("usage: status.py JOBID", file=sys.stderr)
        return 2
    jobid = sys.argv[1].split(";")[0]
    state, transient = scontrol(jobid)
    if state is None and transient:
        print("running")  # the controller is busy: ask again at the next check
        return 0
    if state is None:
        state = sacct(jobid)
    v = verdict(state) if state else None
    if v is None:
        print(f"status.py: job {jobid}: unknown to scontrol and sacct (state {state!r}); taken as failed",
              file=sys.stderr)
        v = "failed"
    print(v)
    return 0


if __name__ == "__main__":
    sys.exit(main())
