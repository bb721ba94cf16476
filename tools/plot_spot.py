#!/usr/bin/python3
"""Depth of the surface under a stationary beam over time and over power (issue 18).

Usage: plot_spot.py OUT [FIGURE.png]

OUT is the folder of `slmsim run scenarios/stationary_spot.toml` (a sweep over beam.power: OUT/run_NNN/)
or one run folder. From every frame of each run (points.pvd, the material points of the `track` kind) it
takes the column of points on the beam axis (|x|, |y| < h/2, h the node spacing of the summary) and
measures
  - depth: how far the top of that column lies below the plate's top at the start (m): the surface
    depression, from the recoil pressure pushing the liquid aside and from the points that evaporated;
  - displaced: the part of it that is motion, −u_z of the column's top point (the recoil's share);
  - rim: how far the highest point of the body lies above the plate's top (the liquid pushed up);
  - peak temperature of the frame.
Writes FIGURE (default OUT/spot_depression.png: depth and peak temperature over time per power, and
the final and deepest depth, the rim and the peak temperature over power) and spot_depression.csv
beside it (power_W, time_s, depth_m, displaced_m, rim_m, peak_temperature_K).
"""
import json
import os
import sys
import tomllib
import xml.etree.ElementTree as ET

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import meshio  # noqa: E402
import numpy as np  # noqa: E402


def run_folders(out):
    runs = sorted(os.path.join(out, d) for d in os.listdir(out) if d.startswith("run_"))
    return runs if runs else [out]


def frames(run):
    tree = ET.parse(os.path.join(run, "points.pvd"))
    for ds in tree.getroot().iter("DataSet"):
        yield float(ds.get("timestep")), os.path.join(run, ds.get("file"))


def measure(run):
    with open(os.path.join(run, "scenario.resolved.toml"), "rb") as f:
        sc = tomllib.load(f)
    power = float(sc["beam"]["power"])
    with open(os.path.join(run, "summary.json")) as f:
        summary = json.load(f)
    h = float(summary.get("discretisation.spacing", sc["discretisation"].get("spacing", 10e-6)))
    rows, top0 = [], None
    for t, path in frames(run):
        m = meshio.read(path)
        x = m.points
        axis = (np.abs(x[:, 0]) < 0.5 * h) & (np.abs(x[:, 1]) < 0.5 * h)
        if not axis.any():  # the whole column evaporated: take the nearest points to the axis
            r = np.hypot(x[:, 0], x[:, 1])
            axis = r <= r.min() + 0.5 * h
        k = np.flatnonzero(axis)[np.argmax(x[axis, 2])]
        u = m.point_data.get("displacement")
        top = x[:, 2].max()
        if top0 is None:
            top0 = x[k, 2]
        depth = top0 - x[k, 2]
        displaced = -float(u[k, 2]) if u is not None else float("nan")
        peak = float(np.max(m.point_data["temperature"]))
        rows.append((power, t, depth, displaced, top - top0, peak))
    return power, np.array(rows)


def main():
    if len(sys.argv) < 2:
        print(__doc__)
        return 2
    out = sys.argv[1]
    fig_path = sys.argv[2] if len(sys.argv) > 2 else os.path.join(out, "spot_depression.png")
    data = sorted((measure(r) for r in run_folders(out)), key=lambda pr: pr[0])
    table = np.vstack([rows for _, rows in data])
    csv = os.path.splitext(fig_path)[0] + ".csv"
    np.savetxt(csv, table, delimiter=",", header="power_W,time_s,depth_m,displaced_m,rim_m,peak_temperature_K",
               comments="")
    fig, ax = plt.subplots(1, 3, figsize=(14, 4.2))
    for power, rows in data:
        ax[0].plot(rows[:, 1] * 1e6, rows[:, 2] * 1e6, "o-", label=f"{power:g} W (surface)")
        ax[0].plot(rows[:, 1] * 1e6, rows[:, 3] * 1e6, "--", color=ax[0].lines[-1].get_color(),
                   label=f"{power:g} W (displaced)")
        ax[1].plot(rows[:, 1] * 1e6, rows[:, 5], "o-", label=f"{power:g} W")
    ax[0].set_xlabel("time (µs)")
    ax[0].set_ylabel("depth below the plate top on the axis (µm)")
    ax[0].legend(fontsize=7)
    ax[1].set_xlabel("time (µs)")
    ax[1].set_ylabel("peak temperature (K)")
    ax[1].axhline(3090.0, color="grey", lw=0.8, ls=":")
    ax[1].legend(fontsize=7)
    powers = [p for p, _ in data]
    ax[2].plot(powers, [r[-1, 2] * 1e6 for _, r in data], "o-", label="surface depth (end)")
    ax[2].plot(powers, [r[:, 2].max() * 1e6 for _, r in data], "s--", label="deepest over time")
    ax[2].plot(powers, [r[-1, 3] * 1e6 for _, r in data], "^:", label="displaced (end)")
    ax[2].plot(powers, [r[-1, 4] * 1e6 for _, r in data], "v:", label="rim height (end)")
    ax[2].set_xlabel("beam power (W)")
    ax[2].set_ylabel("depth below / height above the plate top (µm)")
    tw = ax[2].twinx()
    tw.plot(powers, [r[:, 5].max() for _, r in data], "kx-", label="peak temperature (right)")
    tw.set_ylabel("peak temperature over the run (K)")
    lines = ax[2].get_legend_handles_labels()
    more = tw.get_legend_handles_labels()
    ax[2].legend(lines[0] + more[0], lines[1] + more[1], fontsize=7)
    fig.suptitle("stationary spot on a bare plate: surface depression under the beam axis")
    fig.tight_layout()
    fig.savefig(fig_path, dpi=120)
    for power, rows in data:
        print(f"{power:g} W: depth {rows[-1, 2] * 1e6:.2f} um (deepest {rows[:, 2].max() * 1e6:.2f}), "
              f"displaced {rows[-1, 3] * 1e6:.2f} um, rim {rows[-1, 4] * 1e6:.2f} um, "
              f"peak {rows[:, 5].max():.0f} K")
    print(f"wrote {fig_path} and {csv}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
