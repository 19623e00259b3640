"""What every closeup-bench smoke test does first: run one benchmark in a
fresh output folder and require exit 0 with nothing on stderr. No timing is
checked (timings belong in benchmarks)."""
import os
import shutil
import subprocess
import sys


def fail(name, msg):
    sys.exit(f"{name}: {msg}")


def run_bench(name, bench_args):
    """Runs `CLOSEUP_BENCH bench_args... [extra args]` from the command line
    `name.py CLOSEUP_BENCH OUT_DIR [extra args...]`, with OUT_DIR emptied and
    made first; bench_args may name OUT_DIR as "{out}". Returns (stdout, out)."""
    if len(sys.argv) < 3:
        fail(name, f"usage: {name}.py CLOSEUP_BENCH OUT_DIR [bench args...]")
    bench, out = sys.argv[1], sys.argv[2]
    shutil.rmtree(out, ignore_errors=True)  # no result of an earlier run may pass for this one's
    os.makedirs(out)
    args = [a.replace("{out}", out) for a in bench_args]
    p = subprocess.run([bench] + args + sys.argv[3:], capture_output=True, text=True)
    if p.returncode != 0:
        fail(name, f"exit {p.returncode}\nstdout:\n{p.stdout}\nstderr:\n{p.stderr}")
    if p.stderr.strip():
        fail(name, f"a successful run printed on stderr:\n{p.stderr}")
    return p.stdout, out
