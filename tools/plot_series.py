#!/usr/bin/env python3
"""Plot a slmsim CSV time series (series.csv) into a PNG.

usage: plot_series.py SERIES.csv OUT.png [--title TITLE] [--columns a,b,c]

Every column except `time` gets its own panel (log scale where the values span
several decades), so a user sees at a glance whether a run is sane.
"""
import argparse
import csv
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("csv")
    ap.add_argument("png")
    ap.add_argument("--title", default="")
    ap.add_argument("--columns", default="", help="comma-separated subset of columns to plot")
    a = ap.parse_args()
    with open(a.csv, newline="") as f:
        rows = list(csv.reader(f))
    if len(rows) < 2:
        print(f"{a.csv}: no data rows", file=sys.stderr)
        return 2
    header, data = rows[0], [[float(v) for v in r] for r in rows[1:]]
    cols = {h: [r[i] for r in data] for i, h in enumerate(header)}
    xname = header[0]
    names = [h for h in header[1:] if not a.columns or h in a.columns.split(",")]
    n = len(names)
    ncols = 2 if n > 3 else 1
    nrows = math.ceil(n / ncols)
    fig, axes = plt.subplots(nrows, ncols, figsize=(6.5 * ncols, 2.2 * nrows), sharex=True, squeeze=False)
    for k, name in enumerate(names):
        ax = axes[k // ncols][k % ncols]
        y = cols[name]
        ax.plot(cols[xname], y, lw=1.2)
        pos = [v for v in y if v > 0]
        if pos and len(pos) == len(y) and max(pos) / min(pos) > 1e3:
            ax.set_yscale("log")
        ax.set_ylabel(name.replace("_", " "), fontsize=8)
        ax.grid(alpha=0.3)
    for k in range(n, nrows * ncols):
        axes[k // ncols][k % ncols].axis("off")
    for ax in axes[-1]:
        ax.set_xlabel(f"{xname} [s]")
    fig.suptitle(a.title or os.path.basename(a.csv), fontsize=10)
    fig.tight_layout()
    tmp = a.png + ".tmp.png"
    fig.savefig(tmp, dpi=110)
    os.replace(tmp, a.png)
    return 0


if __name__ == "__main__":
    sys.exit(main())
