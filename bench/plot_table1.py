#!/usr/bin/env python3
"""Plots closeup-bench table1's CSVs (DIR/table1.csv, DIR/table1_fits.csv):
how the cost grows with closeup count (at the largest fitting radius and at
a fixed radius), image size and volume size, log-log, the measured points
and the fitted power law t = a x^b with its exponent. Writes DIR/table1.png."""
import csv
import os
import sys

import matplotlib

matplotlib.use("Agg")  # no display: files only
import matplotlib.pyplot as plt  # noqa: E402

PANELS = [
    ("table1", "closeups", "closeups (largest fitting radius)"),
    ("count_fixed_r", "closeups", "closeups (fixed radius)"),
    ("image_size", "image_px", "image edge (px)"),
    ("volume_size", "ct_voxels", "CT voxels"),
]
SERIES = [("frame_ms", "full frame", "tab:blue"), ("closeups_ms", "closeups only", "tab:red")]


def main():
    if len(sys.argv) != 2:
        sys.exit("usage: plot_table1.py DIR")
    d = sys.argv[1]
    rows = list(csv.DictReader(open(os.path.join(d, "table1.csv"))))
    fits = {(f["sweep"], f["y"]): f for f in csv.DictReader(open(os.path.join(d, "table1_fits.csv")))}
    fig, axes = plt.subplots(2, 2, figsize=(10, 8), dpi=100)
    for ax, (sweep, xcol, xlabel) in zip(axes.flat, PANELS):
        pts = [r for r in rows if r["sweep"] == sweep]
        if not pts:
            ax.set_visible(False)
            continue
        xs = [float(r[xcol]) for r in pts]
        for ycol, name, colour in SERIES:
            ys = [float(r[ycol]) for r in pts]
            f = fits.get((sweep, ycol))
            label = name
            if f:
                a, b = float(f["prefactor"]), float(f["exponent"])
                lo, hi = min(xs), max(xs)
                n = 50
                fx = [lo * (hi / lo) ** (i / (n - 1)) for i in range(n)] if hi > lo else [lo]
                ax.plot(fx, [a * x**b for x in fx], color=colour, lw=1, ls="--")
                label = f"{name}: exponent {b:.2f}"
            ax.scatter(xs, ys, color=colour, label=label, zorder=3)
        if sweep == "table1":
            paper = [(float(r["closeups"]), 1000.0 / float(r["paper_fps"])) for r in pts if r["paper_fps"]]
            if paper:
                ax.scatter([p[0] for p in paper], [p[1] for p in paper], marker="x", color="black",
                           label="paper (8800GTX), 1000/fps")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(xlabel)
        ax.set_ylabel("median time (ms)")
        ax.set_title(sweep.replace("_", " "))
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle("closeup-bench table1: cost growth (power-law fits, least squares on log-log)")
    fig.tight_layout()
    out = os.path.join(d, "table1.png")
    tmp = out + ".tmp.png"
    fig.savefig(tmp)
    os.replace(tmp, out)  # never a half-written plot


if __name__ == "__main__":
    main()
