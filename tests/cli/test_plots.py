#!/usr/bin/env python3
"""tools/plot_series.py and tools/plot_sweep.py draw the figure each study needs (issue 15).

On synthetic series of each kind's columns: one stacked energy-ledger panel, the beam power,
temperatures in one panel, counts of states in one, units on every y axis and on the time axis
(µs/ms scaled), no panel for a constant column (it is listed in the title), and the title does not
overlap a panel. The sweep plot lists the constant columns (Fig. 16's enlarge factor) in its title
and has units on its axes. Each PNG is also written to the work folder for a look.
"""
import csv
import importlib.util
import math
import os
import sys
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import cliutil  # noqa: E402
from cliutil import work_path  # noqa: E402

LASER_DEM = ["time", "emitted", "absorbed", "reflected_out", "in_flight", "cut_off", "stored_change", "carried_away",
             "surface_loss", "max_temperature", "mean_temperature", "solid", "melting", "liquid", "evaporating",
             "removed"]
FUSION = ["time", "emitted", "absorbed", "stored_change", "dirichlet", "structural", "vaporised", "ejected",
          "imbalance", "max_temperature", "mean_temperature", "liquid_points", "melted_points", "evaporated_points",
          "removed_points", "kinetic_energy", "surface_energy", "particle_centroid_z", "newton_iterations",
          "substeps", "enlarge"]
POWDER = ["time", "kinetic_energy", "kinetic_energy_per_particle", "potential_energy", "max_speed", "contacts",
          "wall_contacts", "max_overlap_ratio", "neighbour_builds"]


def load(name):
    path = os.path.join(cliutil.SOURCE, "tools", name)
    spec = importlib.util.spec_from_file_location(name[:-3], path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def synthetic(path, columns, end):
    """A series with a 60 % pulse: energies grow, temperatures rise, counts change; cut_off and the
    surface loss stay 0, enlarge stays 1.01 (constant columns)."""
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(columns)
        for k in range(51):
            t = end * k / 50
            on = min(t, 0.6 * end)
            row = []
            for c in columns:
                v = {"time": t, "emitted": 6.0 * on, "absorbed": 3.6 * on, "reflected_out": 2.2 * on,
                     "in_flight": 0.2 * on * (t < 0.6 * end), "stored_change": 3.0 * on, "carried_away": 0.6 * on,
                     "max_temperature": 300 + 3000 * math.sin(on / end), "mean_temperature": 300 + 100 * on / end,
                     "enlarge": 1.01, "cut_off": 0.0, "surface_loss": 0.0, "evaporating": 0.0,
                     "particle_centroid_z": 4e-5 - 1e-6 * k / 50}.get(c)
                row.append(v if v is not None else float(k % 7 + k))
            w.writerow(row)
    return path


class SeriesPlot(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.mod = load("plot_series.py")

    def figure(self, name, columns, end):
        path = synthetic(work_path(name + ".csv"), columns, end)
        fig = self.mod.make_figure(path, f"{name}: synthetic")
        fig.savefig(work_path(name + ".png"), dpi=80)
        return fig

    def axes(self, fig):
        return [ax for ax in fig.axes if ax.axison]

    def check_common(self, fig, time_unit):
        fig.canvas.draw()
        renderer = fig.canvas.get_renderer()
        title = fig._suptitle.get_window_extent(renderer)
        for ax in self.axes(fig):
            ylabel = ax.get_ylabel()
            self.assertTrue("[" in ylabel or ylabel == "count", f"panel {ax.get_title()!r}: no unit in {ylabel!r}")
            self.assertFalse(title.overlaps(ax.get_tightbbox(renderer)), f"the title overlaps {ax.get_title()!r}")
        bottom = [ax.get_xlabel() for ax in self.axes(fig) if ax.get_xlabel()]
        self.assertTrue(bottom and all(f"[{time_unit}]" in x for x in bottom), bottom)

    def panel(self, fig, title):
        found = [ax for ax in self.axes(fig) if ax.get_title() == title]
        self.assertEqual(len(found), 1, f"one panel {title!r}: {[a.get_title() for a in self.axes(fig)]}")
        return found[0]

    def test_laser_dem(self):
        fig = self.figure("laser_dem", LASER_DEM, 1.8e-3)
        self.check_common(fig, "µs")
        ledger = self.panel(fig, "energy ledger")
        self.assertGreaterEqual(len(ledger.collections), 3, "the destinations are stacked")
        self.assertEqual(len(self.panel(fig, "temperatures").lines), 2)
        self.assertEqual(len(self.panel(fig, "states and contacts").lines), 4)  # evaporating is constant
        self.panel(fig, "beam power")
        self.assertEqual(len(self.axes(fig)), 4)
        self.assertIn("constant: cut off = 0", fig._suptitle.get_text())

    def test_otm_fusion_shows_the_power(self):
        fig = self.figure("otm_fusion", FUSION, 4e-4)
        self.check_common(fig, "µs")
        self.panel(fig, "beam power")
        self.panel(fig, "energy ledger")
        self.assertIn("enlarge = 1.01", fig._suptitle.get_text())
        self.assertIn("sum per CSV row", self.panel(fig, "newton iterations").get_ylabel())

    def test_powder_bed(self):
        fig = self.figure("powder_bed", POWDER, 0.05)
        self.check_common(fig, "ms")
        self.assertEqual(len(self.panel(fig, "states and contacts").lines), 2)


class SweepPlot(unittest.TestCase):
    def test_constant_columns_are_said_in_the_title(self):
        mod = load("plot_sweep.py")
        path = work_path("sweep.csv")
        with open(path, "w") as f:
            f.write("run,beam.power,result.max_temperature,newton.enlarge,energy.absorbed\n")
            for i, p in enumerate([2, 6, 9, 14]):
                f.write(f"{i},{p},{300 + 200 * p},1.01,{p * 1e-5}\n")
        fig = mod.make_figure(path, "sweep of beam.power")
        fig.savefig(work_path("sweep.png"), dpi=80)
        self.assertIn("newton.enlarge = 1.01", fig._suptitle.get_text())
        axes = [ax for ax in fig.axes if ax.axison]
        self.assertEqual(len(axes), 2)
        for ax in axes:
            self.assertIn("[", ax.get_ylabel())
        self.assertIn("beam.power [W]", axes[-1].get_xlabel())


if __name__ == "__main__":
    cliutil.main()
