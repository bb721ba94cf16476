#!/usr/bin/env python3
"""Plot a slmsim CSV time series (series.csv) into a PNG, one figure per study.

usage: plot_series.py SERIES.csv OUT.png [--title TITLE] [--columns a,b,c]

The columns are grouped by what they measure (one panel each, units on every axis):
  energy ledger   the destinations of the emitted energy stacked (stored, carried away, reflected
                  out, ...), the emitted energy and the absorbed subtotal as lines [J]
  beam power      d(emitted)/dt [W]
  temperatures    max / mean / min temperature [K]
  states, counts  particles or points per state, contacts [-]
  other columns   their own panel with their unit
Columns that are constant over the run are listed as text instead of a panel. The time axis is in
s, ms or µs as the run's length asks. The title carries the run's key parameters, read from
scenario.resolved.toml next to the CSV when it is there.
"""
import argparse
import csv
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

# Destinations of the emitted energy (stacked) and the lines drawn over them.
LEDGER_PARTS = ["stored_change", "carried_away", "surface_loss", "reflected_out", "in_flight", "cut_off",
                "dirichlet", "structural", "vaporised", "ejected"]
LEDGER_LINES = ["emitted", "absorbed"]
TEMPERATURES = ["max_temperature", "mean_temperature", "min_temperature"]
COUNTS = ["solid", "melting", "liquid", "evaporating", "removed", "liquid_points", "melted_points",
          "evaporated_points", "removed_points", "contacts", "wall_contacts"]
DEM_ENERGY = ["kinetic_energy", "kinetic_energy_per_particle", "surface_energy", "total_energy"]
UNITS = {
    "max_speed": "m/s", "max_overlap_ratio": "overlap / radius", "neighbour_builds": "count (cumulative)",
    "imbalance": "J", "volume": "m³", "moment_1": "m²", "moment_2": "m²", "moment_3": "m²",
    "radius_moments": "m", "radius_volume": "m", "l2_measure": "-", "mean_pressure": "Pa",
    "newton_iterations": "sum per CSV row", "cg_iterations": "sum per CSV row",
    "reseeds": "count (cumulative)", "particle_centroid_z": "m", "substeps": "per CSV row",
    "enlarge": "factor", "potential_energy": "J",
}


def label(name):
    return name.replace("_", " ")


def time_axis(t):
    span = max(t) - min(t) if t else 0.0
    if span < 2e-3:
        return [v * 1e6 for v in t], "time [µs]"
    if span < 2.0:
        return [v * 1e3 for v in t], "time [ms]"
    return t, "time [s]"


def key_parameters(folder):
    """One line of the run's key parameters from scenario.resolved.toml (empty if unreadable)."""
    path = os.path.join(folder, "scenario.resolved.toml")
    try:
        import tomllib
        with open(path, "rb") as f:
            s = tomllib.load(f)
    except Exception:
        return ""
    parts = []
    beam = s.get("beam", {})
    if beam:
        p = f"P = {beam.get('power', 0):g} W"
        if beam.get("duration"):
            p += f" × {beam['duration'] * 1e3:g} ms"
        parts.append(p)
        if beam.get("radius"):
            parts.append(f"beam radius {beam['radius'] * 1e6:g} µm")
        if beam.get("speed"):
            parts.append(f"{beam['speed']:g} m/s")
        if beam.get("scan_path"):
            parts.append("scan path " + os.path.basename(beam["scan_path"]))
    source = s.get("source")
    if source == "rays":
        rays = s.get("rays", {})
        model = rays.get("reflectance", "")
        detail = {"zohdi": f"Zohdi n = {rays.get('n_ratio', '?')}, μ = {rays.get('mu_ratio', '?')}",
                  "static": f"R = {rays.get('reflectance_value', '?')}",
                  "fresnel": f"Fresnel n = {rays.get('n', '?')}, κ = {rays.get('kappa', '?')}"}.get(model, model)
        parts.append(f"rays ({detail})")
    elif source == "volumetric":
        vol = s.get("volumetric", {})
        parts.append(f"volumetric (α = {vol.get('absorptivity', '?')})")
    powder = s.get("powder", {})
    if powder and s.get("kind") == "powder_bed":
        parts.append(f"{powder.get('count', '?')} particles, r = {powder.get('r_min', 0) * 1e6:g}-"
                     f"{powder.get('r_max', 0) * 1e6:g} µm")
    mat = s.get("material", {})
    if mat.get("youngs_modulus_scale", 1.0) != 1.0:
        parts.append(f"E × {mat['youngs_modulus_scale']:g}")
    t = s.get("time", {})
    if t.get("dt"):
        parts.append(f"Δt = {t['dt']:g} s")
    return ", ".join(parts)


def panels_for(names, cols):
    """[(title, ylabel, kind, [columns])] in display order; kind is 'ledger' or 'lines'."""
    used, panels = set(), []

    def take(group):
        got = [c for c in group if c in names and c not in used]
        used.update(got)
        return got

    ledger = take(LEDGER_LINES + LEDGER_PARTS)
    if ledger:
        panels.append(("energy ledger", "energy [J]", "ledger", ledger))
        if "emitted" in ledger:
            panels.append(("beam power", "power [W]", "power", ["emitted"]))
    temps = take(TEMPERATURES)
    if temps:
        panels.append(("temperatures", "temperature [K]", "lines", temps))
    counts = take(COUNTS)
    if counts:
        panels.append(("states and contacts", "count", "lines", counts))
    energies = take(DEM_ENERGY)
    if energies:
        panels.append(("energies", "energy [J]", "lines", energies))
    for n in names:
        if n not in used:
            used.add(n)
            panels.append((label(n), f"{label(n)} [{UNITS.get(n, '-')}]", "lines", [n]))
    return panels


def draw(ax, kind, group, x, cols, t_seconds):
    if kind == "ledger":
        parts = [c for c in group if c in LEDGER_PARTS and any(v != 0 for v in cols[c])]
        stackable = [c for c in parts if min(cols[c]) >= 0]
        if stackable:
            ax.stackplot(x, *[cols[c] for c in stackable], labels=[label(c) for c in stackable], alpha=0.75)
        for c in parts:
            if c not in stackable:  # negative (e.g. heat leaving through a boundary): a line
                ax.plot(x, cols[c], lw=1.2, label=label(c))
        for c, style in (("emitted", "k-"), ("absorbed", "k--")):
            if c in group:
                ax.plot(x, cols[c], style, lw=1.3, label=label(c))
    elif kind == "power":
        e = cols["emitted"]
        power = [0.0] + [(e[i] - e[i - 1]) / (t_seconds[i] - t_seconds[i - 1]) if t_seconds[i] > t_seconds[i - 1]
                         else 0.0 for i in range(1, len(e))]
        ax.step(x, power, where="pre", lw=1.2, color="tab:red", label="d(emitted)/dt")
    else:
        for c in group:
            ax.plot(x, cols[c], lw=1.2, label=label(c))
        ys = [v for c in group for v in cols[c]]
        pos = [v for v in ys if v > 0]
        # Log where the positive values span decades and none is negative (zeros are left out).
        if pos and min(ys) >= 0 and len(pos) > 1 and max(pos) / min(pos) > 1e3:
            ax.set_yscale("log")
    if kind != "power" and (len(group) > 1 or kind == "ledger"):
        ax.legend(fontsize=6.5, loc="best", ncol=2 if len(group) > 4 else 1, framealpha=0.8)


def make_figure(csv_path, title="", columns=""):
    """The figure of a series.csv (None if it has no data rows)."""
    with open(csv_path, newline="") as f:
        rows = list(csv.reader(f))
    if len(rows) < 2:
        return None
    header, data = rows[0], [[float(v) for v in r] for r in rows[1:]]
    cols = {h: [r[i] for r in data] for i, h in enumerate(header)}
    t_seconds = cols[header[0]]
    x, xlabel = time_axis(t_seconds)
    names = [h for h in header[1:] if not columns or h in columns.split(",")]
    constant = [n for n in names if len(set(cols[n])) == 1 and n not in LEDGER_LINES]
    names = [n for n in names if n not in constant]
    panels = panels_for(names, cols)
    n = max(len(panels), 1)
    ncols = 2 if n > 3 else 1
    nrows = math.ceil(n / ncols)
    fig, axes = plt.subplots(nrows, ncols, figsize=(6.5 * ncols, 2.5 * nrows + 0.9), sharex=True, squeeze=False,
                             layout="constrained")
    for k, (panel_title, ylabel, kind, group) in enumerate(panels):
        ax = axes[k // ncols][k % ncols]
        draw(ax, kind, group, x, cols, t_seconds)
        ax.set_title(panel_title, fontsize=8.5)
        ax.set_ylabel(ylabel, fontsize=8)
        ax.tick_params(labelsize=7)
        if ax.get_yscale() == "linear":
            ax.ticklabel_format(axis="y", useOffset=False, style="sci", scilimits=(-3, 4))
        ax.grid(alpha=0.3)
    for k in range(len(panels), nrows * ncols):
        axes[k // ncols][k % ncols].axis("off")
    for ax in axes[-1]:
        ax.set_xlabel(xlabel, fontsize=8)
    for row in axes:  # shared x: tick labels on every panel that has no panel below it
        for ax in row:
            ax.xaxis.set_tick_params(labelbottom=True)
    title = title or os.path.basename(csv_path)
    params = key_parameters(os.path.dirname(os.path.abspath(csv_path)))
    if constant:
        params += ("\n" if params else "") + "constant: " + ", ".join(
            f"{label(c)} = {cols[c][0]:g}" for c in constant)
    fig.suptitle(title + ("\n" + params if params else ""), fontsize=9)
    return fig


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("csv")
    ap.add_argument("png")
    ap.add_argument("--title", default="")
    ap.add_argument("--columns", default="", help="comma-separated subset of columns to plot")
    a = ap.parse_args()
    fig = make_figure(a.csv, a.title, a.columns)
    if fig is None:
        print(f"{a.csv}: no data rows", file=sys.stderr)
        return 2
    tmp = a.png + ".tmp.png"
    fig.savefig(tmp, dpi=110)
    os.replace(tmp, a.png)
    return 0


if __name__ == "__main__":
    sys.exit(main())
