#!/usr/bin/env python3
"""Smoke test of `closeup-bench insert` at a small size: it must exit 0 with
nothing on stderr, print the demo's organ rows and one row per scene whose
counts are consistent (no more crossing insertions than insertions), and
write a CSV with one row per insertion. No timing is checked.

usage: bench_insert_smoke.py CLOSEUP_BENCH OUT_DIR [bench args...]"""
import csv
import os
import re

from bench_smoke import fail as bench_fail, run_bench


def fail(msg):
    bench_fail("bench_insert_smoke", msg)


def main():
    stdout, out = run_bench("bench_insert_smoke", ["insert", "--csv", "{out}/insert.csv"])
    if len(re.findall(r"^demo\s+\+ \w+\s+new fan crossing: start \d+  after \d+", stdout, re.M)) != 4:
        fail(f"not four organ rows in:\n{stdout}")
    runs = None
    for name in ("demo", "hotspots", "body-16", "body-32"):
        m = re.search(rf"^{name}\s+\d+\+1\s+(\d+) insertions \(\s*(\d+) with a free spot crossing no fan\)\s+"
                      rf"new fan crossing: start\s+(\d+) .*after\s+(\d+) ", stdout, re.M)
        if not m:
            fail(f"no '{name}' row in:\n{stdout}")
        n, avoidable, start, after = map(int, m.groups())
        if n < 1 or avoidable > n or start > n or after > n:
            fail(f"inconsistent '{name}' row: {m.group(0)}")
        runs = n
    with open(os.path.join(out, "insert.csv")) as f:
        rows = list(csv.DictReader(f))
    if len(rows) != 4 * runs:
        fail(f"{len(rows)} CSV rows, expected {4 * runs}")
    for r in rows:
        if int(r["start_crossings"]) < 0 or float(r["after_anchor_px"]) < 0.0:
            fail(f"bad CSV row {r}")


if __name__ == "__main__":
    main()
