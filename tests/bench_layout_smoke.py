#!/usr/bin/env python3
"""Smoke test of `closeup-bench layout --quick` at a tiny size: it must exit
0 with nothing on stderr, print its quality rows, a time row per closeup
count with its stage row and the fitted power laws, and write a CSV whose scaling rows hold
positive times. No timing is checked (timings belong in benchmarks).

usage: bench_layout_smoke.py CLOSEUP_BENCH OUT_DIR [bench args...]"""
import csv
import math
import os
import re

from bench_smoke import fail as bench_fail, run_bench


def fail(msg):
    bench_fail("bench_layout_smoke", msg)


def main():
    stdout, out = run_bench("bench_layout_smoke", ["layout", "--quick", "--csv", "{out}/layout.csv"])
    path = os.path.join(out, "layout.csv")
    for name in ("demo", "body-16", "body-32"):
        if not re.search(rf"^{name}\s", stdout, re.M):
            fail(f"no '{name}' quality row in:\n{stdout}")
    times = re.findall(r"^\s+(\d+) closeups\s+layout\s+([\d.]+) ms.*drag step\s+([\d.]+) ms", stdout, re.M)
    if len(times) < 3:
        fail(f"fewer than 3 time rows in:\n{stdout}")
    stages = re.findall(r"^\s+stages of the last run \(([\d.]+) ms\): start ([\d.]+)\s+forces ([\d.]+)\s+Box2D ([\d.]+)"
                        r"\s+separation ([\d.]+)\s+fan order ([\d.]+)\s+saliency ([\d.]+) ms", stdout, re.M)
    if len(stages) != len(times):
        fail(f"not one stage row per time row in:\n{stdout}")
    for (n, _, _), (total, *st) in zip(times, stages):
        if sum(float(v) for v in st) > float(total) + 0.1 * len(st):  # printed to 0.1 ms
            fail(f"{n} closeups: stages {st} add up to more than the run's {total} ms")
    fit = re.search(r"fit: layout (\S+) ms \* n\^(\S+), drag step (\S+) ms \* n\^(\S+)", stdout)
    if not fit or not all(math.isfinite(float(v)) for v in fit.groups()):
        fail(f"no finite power-law fit in:\n{stdout}")
    with open(path, newline="") as f:
        rows = [r for r in csv.DictReader(f) if r["scene"].startswith("scaling-")]
    if len(rows) != len(times) or not all(float(r["layout_ms"]) > 0.0 for r in rows):
        fail(f"scaling rows of {path} missing or without positive times: {rows}")


if __name__ == "__main__":
    main()
