#!/usr/bin/env python3
"""Meshfree OTM thermal solver heated by a laser (kind = "otm_thermal", issue 5).

- otm_table1.toml (thesis Table 1), reduced (spacing 5 um, dt 1e-5 s, end 1.5 ms), Newton at the
  default 1e-9 K: for rays and the corrected volumetric source the particle absorbs
  (1 - R) P t = 4.5e-4 J; the uncorrected source absorbs less; the mean, lowest and highest end
  temperatures equal H^-1(H(300 K) + E/m) to 1e-6 relative; the energy ledger closes to 1e-12;
  the VTU opens with meshio.
- the same with rays.surface = "indicator" (thesis §5 / Fig. 17: surface points of the LME indicator,
  reflection at their normal plane): static R = 0.25 absorbs exactly 4.5e-4 J (every ray meets a
  surface point); Zohdi's n̂ = 9 absorbs a fraction within [1 - max R, 1 - min R] over 0-60° incidence;
  the VTU carries the surface flags and normals.
- otm_ray_study.toml and otm_enlarge_study.toml (sweeps), two values each: absorbed energy, melting
  and consolidation, equilibrium at the analytical temperature.
- a Newton failure (max_newton_iterations = 1): exit 3, step/quantity/residual named, diagnostic.vtu,
  checkpoint, no summary.
- bad input: a sphere with a negative radius, an unsupported body overlap, a consistent capacity
  with one point per cell, an unknown rays.surface, rays.surface_threshold without the indicator:
  exit 2, key named, no summary written.
"""
import json
import math
import os
import sys
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import cliutil  # noqa: E402
from cliutil import run, describe, work_path, write  # noqa: E402

REDUCED = ["--set", "body.spacing=5e-6", "--set", "time.dt=1e-5", "--set", "time.end=1.5e-3",
           "--set", "rays.set_interval=1e-5", "--set", "output.interval=5e-4", "--set", "output.plot=false"]


def scenario(name):
    return os.path.join(cliutil.SOURCE, "scenarios", name)


def summary(out):
    with open(os.path.join(out, "summary.json")) as f:
        return json.load(f)


class OtmTable1(unittest.TestCase):
    def run_source(self, name, extra, path=None):
        out = work_path(name)
        proc = run(["-q", "run", path or scenario("otm_table1.toml"), "--out", out] + REDUCED + extra, timeout=600)
        self.assertEqual(proc.returncode, 0, describe(proc))
        s = summary(out)
        e, r = s["energy"], s["result"]
        print(f"\n{name}: absorbed {e['absorbed']:.6e} J, analytical end T {r['analytical_end_temperature']:.4f} K, "
              f"simulated {r['end_temperature']:.4f} K, max T {r['max_temperature']:.1f} K, "
              f"{s['discretisation']['material_points']} points, {s['timing']['total_seconds']:.1f} s", file=sys.stderr)
        self.assertLess(abs(e["balance_error_relative"]), 1e-12)
        # Issue 5: the simulated end temperature equals the analytical one to 1e-6 relative, at
        # every material point (the stabilisation lets the nodes equilibrate; docs/otm.md).
        ana = r["analytical_end_temperature"]
        self.assertLess(abs(r["end_temperature_relative_error"]), 1e-6)
        self.assertLess(abs(r["end_temperature_min"] - ana), 1e-6 * ana)
        self.assertLess(abs(r["end_temperature_max"] - ana), 1e-6 * ana)
        self.assertAlmostEqual(s["discretisation"]["volume_sum"], s["discretisation"]["body_volume"],
                               delta=1e-14 * s["discretisation"]["body_volume"])
        return out, s

    def test_rays(self):
        out, s = self.run_source("rays", ["--set", "source=rays"])
        self.assertAlmostEqual(s["energy"]["absorbed"], 4.5e-4, delta=1e-12)
        self.assertLess(abs(s["energy"]["laser_ledger_relative_imbalance"]), 1e-12)
        import meshio
        vtus = sorted(f for f in os.listdir(out) if f.endswith(".vtu"))
        self.assertGreater(len(vtus), 2)
        m = meshio.read(os.path.join(out, vtus[-1]))
        for field in ("temperature", "volume", "absorbed_energy", "phase"):
            self.assertIn(field, m.point_data)
        self.assertEqual(len(m.points), s["discretisation"]["material_points"])

    def test_rays_with_spreading(self):
        # Thesis §5 options: spread each detection over 5 steps and over the points within 6 um;
        # the energy and the end temperature are unchanged (all spread energy is deposited).
        _, s = self.run_source("rays_spread", ["--set", "source=rays", "--set", "rays.spread_steps=5",
                                               "--set", "rays.spread_radius=6e-6"])
        self.assertAlmostEqual(s["energy"]["absorbed"], 4.5e-4, delta=1e-12)
        self.assertEqual(s["energy"]["spread_pending"], 0.0)
        self.assertEqual(s["result"]["spread_steps"], 5)

    def test_rays_indicator_surface_static(self):
        out, s = self.run_source("rays_indicator", ["--set", "source=rays", "--set", "rays.surface=indicator"])
        r = s["result"]
        self.assertEqual(r["ray_surface"], "indicator")
        self.assertGreater(r["ray_absorbers"], 0)
        self.assertLess(r["ray_absorbers"], s["discretisation"]["material_points"])  # interior points are not absorbers
        self.assertAlmostEqual(s["energy"]["absorbed"], 4.5e-4, delta=1e-12)
        self.assertLess(abs(s["energy"]["laser_ledger_relative_imbalance"]), 1e-12)
        import meshio
        vtus = sorted(f for f in os.listdir(out) if f.endswith(".vtu"))
        m = meshio.read(os.path.join(out, vtus[-1]))
        self.assertEqual(int(round(float(m.point_data["surface"].sum()))), r["ray_absorbers"])
        self.assertEqual(m.point_data["surface_normal"].shape, (len(m.points), 3))

    def test_rays_indicator_surface_zohdi(self):
        # Angle-dependent reflectance at the indicator normals. The beam (radius 15 um) lies within
        # the 20 um particle's silhouette: every ray meets a surface point at an incidence below
        # ~60° (asin 0.75 = 49° plus the normals' error), so the absorbed fraction lies between
        # 1 - max R and 1 - min R over 0-60°.
        with open(scenario("otm_table1.toml")) as f:
            text = f.read().replace('reflectance = "static"', 'reflectance = "zohdi"')
        text = "\n".join(line for line in text.splitlines() if not line.startswith(("reflectance_value", "stated_absorptivity")))
        path = work_path("table1_zohdi.toml")
        write(path, text)
        _, s = self.run_source("rays_indicator_zohdi", ["--set", "rays.surface=indicator", "--set",
                                                        "rays.absorb_first_hit_only=false"], path=path)

        def zohdi(c, n=9.0):
            q = math.sqrt(n * n - (1 - c * c))
            return 0.5 * (((c - q) / (c + q)) ** 2 + ((n * n * c - q) / (n * n * c + q)) ** 2)
        rs = [zohdi(math.cos(math.radians(0.1 * k))) for k in range(601)]
        e = s["energy"]
        fraction = e["absorbed"] / e["emitted"]
        print(f"  zohdi at the indicator normals: absorbed fraction {fraction:.6f}, bounds "
              f"[{1 - max(rs):.6f}, {1 - min(rs):.6f}]", file=sys.stderr)
        self.assertGreaterEqual(fraction, 1 - max(rs))
        self.assertLessEqual(fraction, 1 - min(rs))
        self.assertLess(abs(e["laser_ledger_relative_imbalance"]), 1e-12)
        # Every emitted joule is absorbed or reflected out (no ray is left in flight).
        self.assertAlmostEqual(e["absorbed"] + e["reflected_out"], e["emitted"], delta=1e-15)

    def test_volumetric_corrected(self):
        _, s = self.run_source("vol_corrected", ["--set", "source=volumetric"])
        self.assertAlmostEqual(s["energy"]["absorbed"], 4.5e-4, delta=1e-12)

    def test_volumetric_uncorrected(self):
        _, s = self.run_source("vol_uncorrected", ["--set", "source=volumetric", "--set",
                                                   "volumetric.volume_correction=false"])
        self.assertLess(s["energy"]["absorbed"], 4.5e-4)
        self.assertGreater(s["energy"]["absorbed"], 0.0)


class OtmStudies(unittest.TestCase):
    """The study scenarios (sweeps), reduced to two values each."""

    def sweep_rows(self, name, extra):
        import csv
        out = work_path(name)
        proc = run(["-q", "run", scenario(name + ".toml"), "--out", out, "--set", "output.plot=false"] + extra,
                   timeout=600)
        self.assertEqual(proc.returncode, 0, describe(proc))
        with open(os.path.join(out, "sweep.csv"), newline="") as f:
            return list(csv.DictReader(f))

    def test_ray_study(self):
        # Thesis §4.3: 6 W x 20 us, (1 - R) = 0.75 absorbed at the first detection: 9e-5 J in every run.
        rows = self.sweep_rows("otm_ray_study", ["--set", "sweep.values=[1e-7, 1e-6]", "--set", "time.end=2.6e-5"])
        self.assertEqual(len(rows), 2)
        for r in rows:
            self.assertAlmostEqual(float(r["energy.absorbed"]), 0.75 * 6.0 * 20e-6, delta=1e-15)
            self.assertLess(abs(float(r["energy.balance_error_relative"])), 1e-10)
            self.assertGreater(float(r["result.max_temperature"]), 1811.0)  # the neck melts
            self.assertGreater(float(r["result.consolidation_time"]), 20e-6)  # solid again after the pulse
            self.assertEqual(float(r["result.rays_per_second"]), 5e8)
        self.assertEqual([r["result.rays_per_set"] for r in rows], ["50", "500"])

    def test_enlarge_study(self):
        rows = self.sweep_rows("otm_enlarge_study", ["--set", "sweep.values=[1.0, 1.2]", "--set", "time.end=1e-4"])
        self.assertEqual(len(rows), 2)
        for r in rows:
            self.assertAlmostEqual(float(r["energy.absorbed"]), 0.75 * 6.0 * 20e-6, delta=1e-15)
            ana = float(r["result.analytical_end_temperature"])
            self.assertLess(abs(float(r["result.end_temperature"]) - ana), 1e-6 * ana)
            self.assertGreater(float(r["result.equilibrium_time"]), 0.0)
        # A wider support couples more nodes.
        self.assertLess(float(rows[0]["discretisation.mean_neighbours"]), float(rows[1]["discretisation.mean_neighbours"]))


class OtmNewtonGuard(unittest.TestCase):
    def test_failed_newton_stops_with_status_3(self):
        # Issue 7: a Newton solve that fails stops the run naming the step, the quantity and the
        # residual, and leaves a series row, diagnostic.vtu and a checkpoint (no summary).
        out = work_path("newton_fail")
        proc = run(["-q", "run", scenario("otm_table1.toml"), "--out", out] + REDUCED
                   + ["--set", "solver.max_newton_iterations=1"])
        self.assertEqual(proc.returncode, 3, describe(proc))
        for needle in ("step 1 ", "Newton did not converge", "max |ΔΘ|", "max |R|", "W at node", "diagnostic.vtu"):
            self.assertIn(needle, proc.stderr)
        files = os.listdir(out)
        self.assertIn("diagnostic.vtu", files)
        self.assertIn("checkpoint_000000000001.bin", files)
        self.assertNotIn("summary.json", files)
        import meshio
        m = meshio.read(os.path.join(out, "diagnostic.vtu"))
        self.assertIn("temperature", m.point_data)
        with open(os.path.join(out, "series.csv")) as f:
            self.assertEqual(len(f.read().strip().splitlines()), 3)  # header, t = 0, the failing step


class OtmBadInput(unittest.TestCase):
    def bad(self, name, text, *needles):
        path = work_path(name + ".toml")
        write(path, text)
        out = work_path(name + "_out")
        proc = run(["run", path, "--out", out])
        self.assertEqual(proc.returncode, 2, describe(proc))
        for n in needles:
            self.assertIn(n, proc.stderr)
        self.assertFalse(os.path.exists(os.path.join(out, "summary.json")))

    def test_negative_radius(self):
        self.bad("negative_radius", 'kind = "otm_thermal"\n[body]\nspheres = [0.0, 0.0, 0.0, -1e-5]\n',
                 "body.spheres", "radius")

    def test_unsupported_overlap(self):
        self.bad("overlap", 'kind = "otm_thermal"\n[body]\nspheres = [1e-5, 1e-5, 1e-5, 5e-6]\n'
                 'boxes = [0.0, 0.0, 0.0, 1e-5, 1e-5, 1e-5]\n', "body.boxes", "not supported")

    def test_unknown_ray_surface(self):
        self.bad("ray_surface", 'kind = "otm_thermal"\n[body]\nspheres = [0.0, 0.0, 0.0, 2e-5]\n'
                 '[rays]\nsurface = "mesh"\n', "rays.surface", "detection", "indicator")

    def test_surface_threshold_needs_indicator(self):
        self.bad("surface_threshold", 'kind = "otm_thermal"\n[body]\nspheres = [0.0, 0.0, 0.0, 2e-5]\n'
                 '[rays]\nsurface_threshold = 0.3\n', "rays.surface_threshold", "indicator")

    def test_consistent_capacity_needs_points(self):
        self.bad("consistent", 'kind = "otm_thermal"\n[body]\nspheres = [0.0, 0.0, 0.0, 2e-5]\n'
                 '[solver]\ncapacity = "consistent"\n', "solver.capacity", "points_per_edge")


if __name__ == "__main__":
    cliutil.main()
