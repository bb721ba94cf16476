#!/usr/bin/env python3
"""Thermo-mechanical OTM fusion scenario (kind = "otm_fusion", issue 6; thesis §4.5).

- the same, insulated (dirichlet.enabled = false): energy.dirichlet is exactly 0 and the Newton
  residual rounding-sized (issue 14: light fringe nodes were a heat sink).
- scenarios/otm_fusion.toml, one power, cut to 4 steps of 5 us: the run finishes; the thermal
  ledger (stored = absorbed + Dirichlet - structural) closes to 1e-10 of the absorbed energy, the
  laser ledger to 1e-12; the bed is held (rigid and Dirichlet nodes), the particles absorb and
  expand; the VTU series opens with meshio and carries temperature, liquid fraction, displacement.
- a sweep over newton.max_iterations = [1, 30] with no halvings and no enlarge widening: run 0
  fails (result.failed = 1 in its summary and in sweep.csv, a diagnostic.vtu), run 1 succeeds;
  the sweep finishes both and exits with status 3.
- bad input: rays.surface = "indicator", rays.spread_radius, an unknown [mechanics] key, a
  max_enlarge below lme.enlarge, remove_vaporised without LME rebuilds: exit 2, key named, no summary.
  (The removal of vaporised and ejected points is tested in tests/unit/test_otm_fusion_support.cpp;
  the sweep's high powers exercise it, docs/otm_mechanics.md.)
"""
import csv
import json
import os
import sys
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import cliutil  # noqa: E402
from cliutil import run, describe, work_path  # noqa: E402

SHORT = ["--set", "time.end=2e-5", "--set", "output.interval=1e-5", "--set", "output.plot=false",
         "--set", "sweep.values=[6.0]"]


def scenario():
    return os.path.join(cliutil.SOURCE, "scenarios", "otm_fusion.toml")


def summary(path):
    with open(os.path.join(path, "summary.json")) as f:
        return json.load(f)


class OtmFusion(unittest.TestCase):
    def test_short_run_closes_its_ledgers_and_writes_a_readable_series(self):
        out = work_path("fusion_short")
        proc = run(["-q", "run", scenario(), "--out", out] + SHORT, timeout=600)
        self.assertEqual(proc.returncode, 0, describe(proc))
        s = summary(os.path.join(out, "run_000"))
        e, r, d = s["energy"], s["result"], s["discretisation"]
        self.assertFalse(r["failed"])
        self.assertEqual(r["steps"], 4)
        self.assertGreater(e["absorbed"], 0.0)
        self.assertLess(abs(e["balance_error_relative"]), 1e-10)  # measured 4.5e-12 (Newton tolerances)
        self.assertLess(abs(e["laser_ledger_relative_imbalance"]), 1e-12)
        # Emitted = absorbed + reflected out + in flight (rays traced to the end: nothing in flight).
        self.assertAlmostEqual(e["emitted"], e["absorbed"] + e["reflected_out"] + e["in_flight"],
                               delta=1e-12 * e["emitted"])
        self.assertGreater(d["rigid_nodes"], 0)
        self.assertGreater(d["surface_points"], 0)
        self.assertLess(d["particle_points"], d["material_points"])
        # 5 us × 6 W per step at most: nothing melts in 20 us; the heated particles expand upwards.
        self.assertFalse(r["melted"])
        self.assertGreater(r["particle_centroid_z_change"], 0.0)
        # Nothing is near boiling: no point removed, no vapour or spatter energy in the ledger.
        self.assertEqual((r["vaporised_points"], r["ejected_points"]), (0, 0))
        self.assertEqual((e["vaporised"], e["ejected"]), (0.0, 0.0))
        import meshio
        with open(os.path.join(out, "run_000", "points.pvd")) as f:
            frames = [line.split('file="')[1].split('"')[0] for line in f if 'file="' in line]
        self.assertEqual(len(frames), 3)
        m = meshio.read(os.path.join(out, "run_000", frames[-1]))
        self.assertEqual(len(m.points), d["material_points"])
        for field in ("temperature", "liquid_fraction", "displacement", "pressure", "surface"):
            self.assertIn(field, m.point_data)
        self.assertAlmostEqual(max(m.point_data["temperature"]), r["end_temperature_max"], delta=1e-6)

    def test_an_insulated_run_has_no_boundary_flux(self):
        # Issue 14: the fusion geometry without the Dirichlet bottom (and no other losses): no heat may
        # leave. Light fringe nodes (newton.inactive_mass_fraction = 0.1) used to keep their
        # temperature fixed and drained heat, booked as "Dirichlet" (6.6 % of the absorbed energy at 4 W
        # over 0.3 ms). The beam starts over the left particle so that the 4 steps heat it.
        out = work_path("fusion_insulated")
        proc = run(["-q", "run", scenario(), "--out", out] + SHORT +
                   ["--set", "dirichlet.enabled=false", "--set", "output.vtu=false",
                    "--set", "beam.focal_point=[-18e-6, 0.0, 1e-4]"], timeout=600)
        self.assertEqual(proc.returncode, 0, describe(proc))
        s = summary(os.path.join(out, "run_000"))
        e, d = s["energy"], s["discretisation"]
        self.assertEqual(d["dirichlet_nodes"], 0)
        self.assertGreater(e["absorbed"], 1e-6)
        self.assertEqual(e["dirichlet"], 0.0)
        self.assertLess(abs(e["newton_residual"]), 1e-10 * e["absorbed"])
        self.assertLess(abs(e["balance_error_relative"]), 1e-10)
        # All heat stays: stored = absorbed − structural (no vapour, no spatter in 20 us).
        self.assertAlmostEqual(e["stored_change"], e["absorbed"] - e["structural"], delta=1e-10 * e["absorbed"])

    def test_a_failed_run_is_recorded_and_the_sweep_goes_on(self):
        out = work_path("fusion_failure")
        proc = run(["-q", "run", scenario(), "--out", out, "--set", "time.end=1e-5", "--set", "output.plot=false",
                    "--set", "output.vtu=false", "--set", "newton.max_halvings=0", "--set",
                    "newton.enlarge_increment=0", "--set", "sweep.key=newton.max_iterations", "--set",
                    "sweep.values=[1, 30]"], timeout=600)
        self.assertEqual(proc.returncode, 3, describe(proc))
        self.assertIn("1 of 2 runs failed", proc.stderr)
        first = summary(os.path.join(out, "run_000"))["result"]
        self.assertTrue(first["failed"])
        self.assertEqual(first["failure_time"], 0.0)
        self.assertTrue(os.path.exists(os.path.join(out, "run_000", "diagnostic.vtu")))
        self.assertFalse(summary(os.path.join(out, "run_001"))["result"]["failed"])
        with open(os.path.join(out, "sweep.csv")) as f:
            rows = list(csv.DictReader(f))
        self.assertEqual([float(r["result.failed"]) for r in rows], [1.0, 0.0])

    def test_bad_input(self):
        cases = [
            (["--set", "rays.surface=indicator"], "rays.surface"),
            (["--set", "rays.spread_radius=1e-5"], "spread_radius"),
            (["--set", "mechanics.youngs=1"], "mechanics.youngs"),
            (["--set", "newton.max_enlarge=1.0"], "newton.max_enlarge"),
            (["--set", "mechanics.rebuild_shape_functions=false"], "mechanics.remove_vaporised"),
        ]
        for i, (args, key) in enumerate(cases):
            out = work_path(f"fusion_bad_{i}")
            proc = run(["-q", "run", scenario(), "--out", out] + SHORT + args)
            self.assertEqual(proc.returncode, 2, describe(proc))
            self.assertIn(key, proc.stderr)
            self.assertFalse(os.path.exists(os.path.join(out, "summary.json")))


if __name__ == "__main__":
    cliutil.main()
