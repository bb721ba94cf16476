#!/usr/bin/env python3
"""Every scenario file in scenarios/ is run (reduced where needed) and its numbers are checked.

- powder_bed_soft.toml, in full (1608 particles): the bed settles; largest overlap below 1 % of a
  radius; bulk packing fraction in the range of random packings of near-monosized frictional spheres
  (random loose ~0.55 to random close ~0.64); the overall fraction (with the loose surface) is lower.
- powder_bed_thesis.toml (real iron stiffness, dt = 1e-8 s): 3 ms of the drop with settling off
  (the full settle is a benchmark, see bench/README.md): stable, overlaps tiny.
- every file passes `slmsim check`; the built-in default runs.
"""
import glob
import json
import os
import sys
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import cliutil  # noqa: E402
from cliutil import run, describe, work_path  # noqa: E402


def scenario(name):
    return os.path.join(cliutil.SOURCE, "scenarios", name)


def summary(out):
    with open(os.path.join(out, "summary.json")) as f:
        return json.load(f)


class ScenarioFiles(unittest.TestCase):
    def test_every_scenario_file_checks(self):
        files = sorted(glob.glob(os.path.join(cliutil.SOURCE, "scenarios", "*.toml")))
        self.assertGreater(len(files), 0)
        for f in files:
            proc = run(["check", f])
            self.assertEqual(proc.returncode, 0, f + describe(proc))

    def test_soft_thesis_bed_settles_to_a_random_packing(self):
        out = work_path("bed_soft")
        proc = run(["-q", "run", scenario("powder_bed_soft.toml"), "--out", out, "--set", "output.interval=0.05"],
                   timeout=600)
        self.assertEqual(proc.returncode, 0, describe(proc))
        s = summary(out)["result"]
        print(f"\nsoft thesis bed: settled {s['settled']} at {s['settle_time']:.4f} s, packing bulk "
              f"{s['packing_fraction_bulk']:.4f}, overall {s['packing_fraction_overall']:.4f}, "
              f"max overlap/r {s['max_overlap_ratio']:.2e}, contacts {s['contacts']}", file=sys.stderr)
        self.assertTrue(s["settled"])
        self.assertEqual(s["free_particles"], 1608)
        self.assertLess(s["max_overlap_ratio"], 0.01)
        self.assertGreater(s["packing_fraction_bulk"], 0.55)
        self.assertLess(s["packing_fraction_bulk"], 0.64)
        self.assertLess(s["packing_fraction_overall"], s["packing_fraction_bulk"])
        self.assertGreater(s["contacts"], 1608)  # a connected, load-bearing bed: > 2 contacts per particle
        self.assertGreater(s["surface_height"], 2.5e-3)
        self.assertLess(s["surface_height"], 3.6e-3)

    def test_thesis_bed_drop_is_stable(self):
        out = work_path("bed_thesis")
        proc = run(["-q", "run", scenario("powder_bed_thesis.toml"), "--out", out, "--set", "time.end=3e-3",
                    "--set", "settle.enabled=false", "--set", "settle.presettle_youngs_modulus_scale=0",
                    "--set", "output.interval=1e-3"], timeout=600)
        self.assertEqual(proc.returncode, 0, describe(proc))
        s = summary(out)
        self.assertEqual(s["result"]["steps"], 300000)
        self.assertLess(s["result"]["max_overlap_ratio"], 0.01)
        # Energy: the bed has fallen (potential energy dropped) and nothing was created.
        e = s["energy"]
        self.assertLess(e["potential_final"], e["potential_initial"])
        self.assertGreaterEqual(e["dissipated"], -1e-12 * e["potential_initial"])

    def test_builtin_default_runs(self):
        out = work_path("default")
        proc = run(["-q", "run", "--out", out, "--set", "time.end=5e-3"], timeout=600)
        self.assertEqual(proc.returncode, 0, describe(proc))
        self.assertEqual(summary(out)["result"]["free_particles"], 400)


if __name__ == "__main__":
    cliutil.main()
