#!/usr/bin/env python3
"""Smoke test of `closeup-bench table1 --quick` at a tiny size: it must exit
0 with nothing on stderr, print its Table 1 rows and its fits, and write
table1.csv (every row a positive time), table1_fits.csv (finite exponents)
and table1.png.

usage: bench_table1_smoke.py CLOSEUP_BENCH OUT_DIR [bench args...]"""
import csv
import math
import os

from bench_smoke import fail as bench_fail, run_bench


def fail(msg):
    bench_fail("bench_table1_smoke", msg)


def main():
    stdout, out = run_bench("bench_table1_smoke", ["table1", "--quick", "--out", "{out}"])

    # The printed Table 1 rows: closeup count, radius, two times, two fps, the
    # paper's fps, then (overview, composite) ms.
    printed = {}
    for line in stdout.splitlines():
        f = line.split()
        if len(f) == 9 and f[0].isdigit() and f[7].startswith("("):
            printed[int(f[0])] = f
    if sorted(printed) != [1, 4, 16]:
        fail(f"expected printed rows for 1, 4 and 16 closeups, got {sorted(printed)}\n{stdout}")
    if printed[16][6] != "11":
        fail(f"the 16-closeup row must show the paper's 11 fps, got {printed[16]}")
    if stdout.count("exponent b =") != 8:
        fail(f"expected 8 fitted exponents\n{stdout}")

    rows = list(csv.DictReader(open(os.path.join(out, "table1.csv"))))
    sweeps = {r["sweep"] for r in rows}
    if sweeps != {"table1", "count_fixed_r", "image_size", "volume_size"}:
        fail(f"sweeps in table1.csv: {sorted(sweeps)}")
    for i, r in enumerate(rows):
        for col in ("frame_ms", "closeups_ms", "overview_ms", "composite_ms", "radius_px", "frame_fps", "closeups_fps"):
            v = float(r[col])
            if not (math.isfinite(v) and v > 0):
                fail(f"table1.csv row {i + 1} ({r['sweep']}): {col} = {r[col]}, not a positive time")
        if int(r["tiles"]) <= 0:
            fail(f"table1.csv row {i + 1}: no closeup tiles cast")
    # The table's closeups shrink as more must fit.
    t1 = sorted((int(r["closeups"]), float(r["radius_px"])) for r in rows if r["sweep"] == "table1")
    if not all(a[1] >= b[1] for a, b in zip(t1, t1[1:])):
        fail(f"largest fitting radius grows with the closeup count: {t1}")
    fits = list(csv.DictReader(open(os.path.join(out, "table1_fits.csv"))))
    if len(fits) != 8 or not all(math.isfinite(float(f["exponent"])) for f in fits):
        fail(f"table1_fits.csv: {fits}")
    png = os.path.join(out, "table1.png")
    if not os.path.isfile(png) or os.path.getsize(png) < 1000:
        fail("table1.png missing or empty")


if __name__ == "__main__":
    main()
