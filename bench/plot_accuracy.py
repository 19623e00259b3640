#!/usr/bin/env python3
"""Plots closeup-bench accuracy's CSVs: error (99th percentile, log axis;
overview: % of the data range, closeups: % of the colour range 0-1) against
median frame time for each pass, the Pareto front joined and marked, the
default circled. Writes DIR/<csv name>.png."""
import csv
import glob
import os
import sys

import matplotlib

matplotlib.use("Agg")  # no display: files only
import matplotlib.pyplot as plt  # noqa: E402


def label(r):
    if "knob" in r:  # a closeup pass: the knob that row moved
        if r["knob"] == "step":
            return f"step {float(r['step']):g}"
        if r["knob"] == "skip":
            return "no-skip"
        if r["knob"] == "packet":
            return f"p{r['packet']}"
        return f"cutoff {float(r['cutoff']):g}"
    s = r["mode"] if r["mode"] != "sampled" else f"step {float(r['step']):g}"
    if r["skip"] == "0":
        s += " no-skip"
    s += f" p{r['packet']}"
    return s


def plot(path):
    rows = list(csv.DictReader(open(path)))
    if not rows:
        return
    fig, ax = plt.subplots(figsize=(7, 4.5), dpi=110)
    floor = 1e-6  # exact zero errors still show on a log axis
    for r in rows:
        x, y = float(r["ms_median"]), max(float(r["p99_pct"]), floor)
        marker = {"exact": "s", "refined": "D"}.get(r["mode"], "o")
        ax.scatter([x], [y], marker=marker, color="tab:red" if r["front"] == "1" else "tab:gray", zorder=3)
        ax.annotate(label(r), (x, y), textcoords="offset points", xytext=(5, 4), fontsize=7)
        if r["default"] == "1":
            ax.scatter([x], [y], s=260, facecolors="none", edgecolors="tab:blue", linewidths=1.5, zorder=4,
                       label="default")
    front = sorted((float(r["ms_median"]), max(float(r["p99_pct"]), floor)) for r in rows if r["front"] == "1")
    if front:
        ax.plot([p[0] for p in front], [p[1] for p in front], color="tab:red", lw=1, label="Pareto front")
    ax.set_yscale("log")
    ax.set_xlabel("median frame time (ms)")
    closeup = "knob" in rows[0]
    ax.set_ylabel("99th-percentile colour error (% of 0-1)" if closeup else "99th-percentile error (% of range)")
    name = os.path.splitext(os.path.basename(path))[0]
    ax.set_title(f"{name.replace('_', ' ')}: time against error")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    out = os.path.splitext(path)[0] + ".png"
    tmp = out + ".tmp.png"
    fig.savefig(tmp)
    os.replace(tmp, out)  # never a half-written plot


def main():
    if len(sys.argv) != 2:
        sys.exit("usage: plot_accuracy.py DIR")
    files = sorted(glob.glob(os.path.join(sys.argv[1], "*.csv")))
    if not files:
        sys.exit(f"plot_accuracy.py: no CSV in {sys.argv[1]}")
    for f in files:
        plot(f)


if __name__ == "__main__":
    main()
