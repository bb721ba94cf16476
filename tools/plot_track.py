#!/usr/bin/env python3
"""Figures of a track run (docs/track.md).

Usage: plot_track.py RUN/cross_sections.csv RUN/section.png [--title T]

Writes, next to cross_sections.csv:
  section.png   the cross-sections of the solidified track: the surface (all points, grey), the top of
                the fused material (red) and the fusion depth into the plate (blue), one panel per
                section (at most 12, evenly chosen), heights in um over y in um, the section's contact
                angle (contact_angle_deg) in its title
  top_view.png  the points at the end from above (track_points.csv): height z of the topmost point per
                h × h column, the columns whose top point melted outlined and hatched; the x extents of
                the connected beads and of the gaps (beads.csv) as bars below the plot
"""
import argparse
import csv
import math
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

UM = 1e6


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    head = rows[0]
    data = np.array([[float(v) for v in r] for r in rows[1:]]) if len(rows) > 1 else np.zeros((0, len(head)))
    return {name: data[:, i] for i, name in enumerate(head)}


def section_figure(d, title):
    xs = np.unique(d["section_x"])
    pick = xs if len(xs) <= 12 else xs[np.linspace(0, len(xs) - 1, 12).round().astype(int)]
    n = max(1, len(pick))
    cols = min(4, n)
    rows = math.ceil(n / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(max(3.2 * cols, 6.0), 2.6 * rows + 0.6), squeeze=False, sharex=True, sharey=True)
    for i, x in enumerate(pick):
        ax = axes[i // cols][i % cols]
        m = d["section_x"] == x
        y = d["y"][m] * UM
        ax.step(y, d["surface_z"][m] * UM, where="mid", color="0.6", label="surface")
        ax.step(y, d["track_top_z"][m] * UM, where="mid", color="tab:red", label="fused top")
        ax.step(y, -d["fusion_depth"][m] * UM, where="mid", color="tab:blue", label="fusion depth")
        ax.axhline(0.0, color="k", lw=0.6)
        angle = d["contact_angle_deg"][m][0] if "contact_angle_deg" in d and m.any() else float("nan")
        ax.set_title(f"x = {x * UM:.0f} µm" + (f", θ = {angle:.0f}°" if np.isfinite(angle) else ""), fontsize=9)
        if i % cols == 0:
            ax.set_ylabel("z [µm]")
        if i // cols == rows - 1:
            ax.set_xlabel("y [µm]")
    for j in range(n, rows * cols):
        axes[j // cols][j % cols].axis("off")
    axes[0][0].legend(fontsize=7, loc="upper left")
    fig.suptitle(title + "\ncross-sections of the solidified track (plate top at z = 0)", fontsize=10)
    fig.tight_layout()
    return fig


def read_beads(path):
    """Rows of beads.csv: (kind, x_min, x_max, points)."""
    if not os.path.exists(path):
        return []
    with open(path, newline="") as f:
        return [(r["kind"], float(r["x_min"]), float(r["x_max"]), int(r["points"])) for r in csv.DictReader(f)]


def top_view_figure(p, h, title, beads=()):
    """Height of the topmost point in each h × h column; hatched where that point melted."""
    fig, ax = plt.subplots(figsize=(7, 4))
    if len(p.get("x", [])) and h > 0:
        x0, y0 = p["x"].min() - 0.5 * h, p["y"].min() - 0.5 * h
        nx = int(np.ceil((p["x"].max() - x0) / h + 0.5))
        ny = int(np.ceil((p["y"].max() - y0) / h + 0.5))
        top = np.full((ny, nx), np.nan)
        fused = np.zeros((ny, nx))
        ix = np.clip(((p["x"] - x0) / h).astype(int), 0, nx - 1)
        iy = np.clip(((p["y"] - y0) / h).astype(int), 0, ny - 1)
        for k in np.argsort(p["z"]):  # the topmost point of a column is written last
            top[iy[k], ix[k]] = p["z"][k]
            fused[iy[k], ix[k]] = p["melted"][k]
        xe, ye = (x0 + h * np.arange(nx + 1)) * UM, (y0 + h * np.arange(ny + 1)) * UM
        mesh = ax.pcolormesh(xe, ye, top * UM, cmap="viridis", shading="flat")
        fig.colorbar(mesh, ax=ax, label="top z [µm]")
        ax.contourf(0.5 * (xe[1:] + xe[:-1]), 0.5 * (ye[1:] + ye[:-1]), fused, levels=[0.5, 1.5],
                    colors="none", hatches=["////"])
        ax.contour(0.5 * (xe[1:] + xe[:-1]), 0.5 * (ye[1:] + ye[:-1]), fused, levels=[0.5], colors="tab:red",
                   linewidths=1.0)
    if beads and len(p.get("y", [])):
        y_bar = (p["y"].min() - 1.5 * h) * UM
        for k, (kind, a, b, n) in enumerate(beads):
            colour = "tab:red" if kind == "bead" else "0.5"
            ax.plot([a * UM, b * UM], [y_bar - 0.4 * h * UM * (k % 2)] * 2, color=colour, lw=3,
                    solid_capstyle="butt", label=kind if kind not in [q[0] for q in beads[:k]] else None)
        ax.legend(fontsize=7, loc="lower right", title="along x", title_fontsize=7)
    ax.set_xlabel("x [µm]")
    ax.set_ylabel("y [µm]")
    ax.set_aspect("equal")
    ax.set_title(title + "\ntop view at the end (red, hatched: the top point melted)", fontsize=10)
    fig.tight_layout()
    return fig


def make_figures(sections_csv, title):
    d = read_csv(sections_csv)
    points = os.path.join(os.path.dirname(sections_csv), "track_points.csv")
    p = read_csv(points) if os.path.exists(points) else {}
    ys = np.unique(d["y"]) if len(d["y"]) else np.array([])
    h = float(np.min(np.diff(ys))) if len(ys) > 1 else 0.0  # the sections' y bins are one spacing wide
    beads = read_beads(os.path.join(os.path.dirname(sections_csv), "beads.csv"))
    return section_figure(d, title), top_view_figure(p, h, title, beads)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("csv")
    ap.add_argument("png")
    ap.add_argument("--title", default="track")
    a = ap.parse_args()
    sec, top = make_figures(a.csv, a.title)
    sec.savefig(a.png, dpi=120)
    top.savefig(os.path.join(os.path.dirname(a.png), "top_view.png"), dpi=120)


if __name__ == "__main__":
    main()
