#!/usr/bin/env python3
"""Plot the absorbed energy per depth of an absorptivity run (absorption_depth.csv) into a PNG.

usage: plot_absorption.py absorption_depth.csv OUT.png [--title TITLE]

Left: the fraction of the emitted energy absorbed in each depth bin (below the local bed
surface), with multiple reflections and for a single bounce (first hit only). Right: the
cumulative fraction of the absorbed energy. Depth points down, as in the bed, to where 99.9 % of
the absorbed energy lies.
"""
import argparse
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("csv")
    ap.add_argument("png")
    ap.add_argument("--title", default="")
    a = ap.parse_args()
    with open(a.csv, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        print(f"{a.csv}: no data rows", file=sys.stderr)
        return 2
    um = 1e6
    lo = [float(r["depth_min"]) * um for r in rows]
    hi = [float(r["depth_max"]) * um for r in rows]
    multi = [float(r["fraction_of_emitted"]) for r in rows]
    single = [float(r["single_bounce_fraction_of_emitted"]) for r in rows]
    cum = [float(r["cumulative_fraction_of_absorbed"]) for r in rows]
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(9, 4.5), sharey=True)

    def steps(v):
        xs, ys = [], []
        for l, h, x in zip(lo, hi, v):
            xs += [x, x]
            ys += [l, h]
        return xs, ys

    x, y = steps(multi)
    ax.plot(x, y, lw=1.4, label=f"multiple reflections (Σ = {sum(multi):.3f})")
    x, y = steps(single)
    ax.plot(x, y, lw=1.0, ls="--", label=f"single bounce (Σ = {sum(single):.3f})")
    ax.set_xlabel("absorbed fraction of the emitted energy per bin")
    ax.set_ylabel("depth below the local surface (µm)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    # Depth axis down to where 99.9 % of the absorbed energy lies (the CSV holds the full tail).
    deep = next((h for h, c in zip(hi, cum) if c >= 0.999), hi[-1])
    ax.set_ylim(min(hi[-1], 1.15 * deep), 0)
    bx.plot(cum, hi, lw=1.4)
    bx.set_xlabel("cumulative fraction of the absorbed energy")
    bx.set_xlim(0, 1.02)
    bx.grid(alpha=0.3)
    if a.title:
        fig.suptitle(a.title, fontsize=10)
    fig.tight_layout()
    fig.savefig(a.png, dpi=110)
    return 0


if __name__ == "__main__":
    sys.exit(main())
