#!/usr/bin/python3
"""submit.py JOBSCRIPT: sbatch one job of the jamlines workflow (Snakemake 7's --cluster command of
workflow/profiles/slurm) and print its Slurm job id.

From the job's properties: --cpus-per-task = threads, --mem = resources.mem_mb (MB), --time =
resources.runtime (minutes), --partition = resources.slurm_partition, --account =
resources.slurm_account (the resource names of Snakemake's --slurm executor). The environment
may add or override: JAMLINES_SLURM_PARTITION, JAMLINES_SLURM_ACCOUNT, JAMLINES_SLURM_QOS and
JAMLINES_SBATCH_ARGS (more sbatch options, e.g. "--constraint=avx2 --mail-type=FAIL").
Job logs: slurm/<job name>-<job id>.log in the sweep directory."""

import os
import shlex
import subprocess
import sys

from snakemake.utils import read_job_properties


def job_name(props):
    """jamlines-<point>-<rule> (the point's directory, shared by the job's outputs), else the rule."""
    outs = props.get("output") or []
    heads = {o.split("/", 1)[0] for o in outs if "/" in o}
    what = props.get("groupid") if props.get("type") == "group" else props.get("rule", "job")
    if len(heads) == 1:
        return f"jamlines-{heads.pop()}-{what}"
    return f"jamlines-{what}"


def main():
    if len(sys.argv) < 2:
        print("usage: submit.py JOBSCRIPT", file=sys.stderr)
        return 2
    jobscript = sys.argv[-1]
    props = read_job_properties(jobscript)
    res = props.get("resources") or {}
    name = job_name(props)
    os.makedirs("slurm", exist_ok=True)
    cmd = ["sbatch", "--parsable", f"--job-name={name}", f"--output=slurm/{name}-%j.log",
           f"--cpus-per-task={int(props.get('threads') or 1)}"]
    if res.get("mem_mb"):
        cmd.append(f"--mem={int(res['mem_mb'])}M")
    if res.get("runtime"):
        cmd.append(f"--time={int(res['runtime'])}")
    partition = os.environ.get("JAMLINES_SLURM_PARTITION") or res.get("slurm_partition")
    account = os.environ.get("JAMLINES_SLURM_ACCOUNT") or res.get("slurm_account")
    qos = os.environ.get("JAMLINES_SLURM_QOS") or res.get("slurm_qos")
    if partition:
        cmd.append(f"--partition={partition}")
    if account:
        cmd.append(f"--account={account}")
    if qos:
        cmd.append(f"--qos={qos}")
    cmd += shlex.split(os.environ.get("JAMLINES_SBATCH_ARGS", ""))
    cmd.append(jobscript)
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if p.returncode != 0:
        print(f"submit.py: {' '.join(shlex.quote(c) for c in cmd)}: {p.stderr.strip()}", file=sys.stderr)
        return p.returncode
    print(p.stdout.strip().split(";")[0])  # --parsable: "jobid[;cluster]"
    return 0


if __name__ == "__main__":
    sys.exit(main())
