#!/usr/bin/env python3
"""Free liquid drops under surface tension (kind = "otm_droplet", issue 6).

- scenarios/otm_droplet.toml cut to 6 steps: the run finishes; the surface energy starts at
  γ(Θ) 4πa² (areas calibrated to the exact sphere), the volume is kept within 1 % (the Laplace
  compression 2γ/(κ_l a) = 0.2 %), the l = 2 flow squeezes the drop along z (l2 measure < 0), the
  series has one row per step, the VTU series opens with meshio and carries pressure, surface,
  velocity.
- scenarios/otm_two_droplets.toml cut to 3 steps: the pair shortens along its axis, volume kept.
- `slmsim check` accepts both files.
- bad input: an unknown [drop] key, a temperature below the liquidus, a separation above 2,
  an l = 2 velocity on a cube, an unknown mass matrix: exit 2, key named, no summary.
"""
import csv
import json
import math
import os
import sys
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import cliutil  # noqa: E402
from cliutil import run, describe, work_path  # noqa: E402


def scenario(name):
    return os.path.join(cliutil.SOURCE, "scenarios", name)


def summary(path):
    with open(os.path.join(path, "summary.json")) as f:
        return json.load(f)


def series(path):
    with open(os.path.join(path, "series.csv")) as f:
        return list(csv.DictReader(f))


class OtmDroplet(unittest.TestCase):
    def test_short_l2_run(self):
        out = work_path("droplet_short")
        proc = run(["-q", "run", scenario("otm_droplet.toml"), "--out", out, "--threads", "1",
                    "--set", "time.dt=1e-7", "--set", "time.end=6e-7", "--set", "output.interval=3e-7",
                    "--set", "output.plot=false"], timeout=600)
        self.assertEqual(proc.returncode, 0, describe(proc))
        s = summary(out)
        r, e, d = s["result"], s["energy"], s["discretisation"]
        self.assertFalse(r["failed"])
        self.assertEqual(r["steps"], 6)
        a, gamma = r["radius"], r["surface_tension"]
        self.assertAlmostEqual(gamma, 1.92 - 3.97e-4 * (2000.0 - 1811.15), delta=1e-3)  # Brillo & Egry
        self.assertAlmostEqual(e["surface_start"], gamma * 4 * math.pi * a * a, delta=1e-9 * e["surface_start"])
        self.assertLess(abs(r["volume_change"]), 0.01)
        self.assertLess(r["volume_change"], 0.0)  # compressed by the Laplace pressure
        self.assertGreater(r["mean_pressure"], 0.0)
        self.assertLess(r["l2_measure_end"], 0.0)  # v = ε (x, y, −2z): flattened along z first
        self.assertAlmostEqual(r["rayleigh_period"], 2 * math.pi / math.sqrt(8) * r["capillary_time"],
                               delta=1e-12 * r["rayleigh_period"])
        self.assertEqual(r["max_newton_iterations"] <= 10, True)
        rows = series(out)
        self.assertEqual(len(rows), 7)
        for col in ("time", "kinetic_energy", "surface_energy", "volume", "moment_1", "moment_3",
                    "radius_moments", "radius_volume", "l2_measure"):
            self.assertIn(col, rows[0])
        self.assertGreater(float(rows[0]["kinetic_energy"]), 0.0)
        import meshio
        with open(os.path.join(out, "points.pvd")) as f:
            frames = [line.split('file="')[1].split('"')[0] for line in f if 'file="' in line]
        self.assertEqual(len(frames), 3)
        m = meshio.read(os.path.join(out, frames[-1]))
        self.assertEqual(len(m.points), d["material_points"])
        for field in ("pressure", "surface", "velocity", "displacement", "volume"):
            self.assertIn(field, m.point_data)
        self.assertEqual(int(sum(m.point_data["surface"])), d["surface_points"])

    def test_two_drops_start_to_merge(self):
        out = work_path("two_droplets_short")
        proc = run(["-q", "run", scenario("otm_two_droplets.toml"), "--out", out, "--threads", "1",
                    "--set", "time.end=6e-7", "--set", "output.plot=false", "--set", "output.vtu=false"],
                   timeout=600)
        self.assertEqual(proc.returncode, 0, describe(proc))
        r = summary(out)["result"]
        rows = series(out)
        self.assertEqual(r["steps"], 3)
        self.assertLess(float(rows[-1]["moment_3"]), float(rows[0]["moment_3"]))  # shorter along x
        # and rounder (moment_1 itself first shrinks with the 1 % Laplace compression)
        self.assertLess(float(rows[-1]["moment_3"]) / float(rows[-1]["moment_1"]),
                        0.97 * float(rows[0]["moment_3"]) / float(rows[0]["moment_1"]))  # 4.29 -> 4.09
        self.assertGreater(r["radius_moments"], r["merged_radius"])  # not yet one sphere
        self.assertLess(abs(r["volume_change"]), 0.01)
        self.assertAlmostEqual(r["two_drop_radius"], 2 ** (1 / 3) * r["radius"], delta=1e-15)

    def test_check_accepts_the_scenario_files(self):
        for name in ("otm_droplet.toml", "otm_two_droplets.toml"):
            proc = run(["check", scenario(name)])
            self.assertEqual(proc.returncode, 0, describe(proc))
            self.assertIn("valid otm_droplet scenario", proc.stdout + proc.stderr)

    def test_bad_input(self):
        cases = [
            (["--set", "drop.radiu=1e-5"], "drop.radiu"),
            (["--set", "drop.temperature=1500"], "drop.temperature"),
            (["--set", "drop.shape=two_spheres", "--set", "drop.separation=2.5"], "drop.separation"),
            (["--set", "drop.shape=cube"], "drop.l2_velocity"),
            (["--set", "mechanics.mass=diagonal"], "mechanics.mass"),
            (["--set", "mechanics.reseed=always"], "mechanics.reseed"),
            (["--set", "mechanics.reseed_margin=0.5"], "mechanics.reseed_margin"),
            (["--set", "time.max_halvings=-1"], "time.max_halvings"),
            (["--set", "newton.tolerance=1"], "newton.tolerance"),
        ]
        for i, (args, key) in enumerate(cases):
            out = work_path(f"droplet_bad_{i}")
            proc = run(["-q", "run", scenario("otm_droplet.toml"), "--out", out] + args)
            self.assertEqual(proc.returncode, 2, describe(proc))
            self.assertIn(key, proc.stderr)
            self.assertIn("otm_droplet.toml", proc.stderr)
            self.assertFalse(os.path.exists(os.path.join(out, "summary.json")))


if __name__ == "__main__":
    cliutil.main()
