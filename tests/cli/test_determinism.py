#!/usr/bin/env python3
"""The same scenario with --threads 1 and --threads 2 gives byte-identical results.

particles.csv, series.csv, particles.pvd and every particles_NNNNNN.vtu must match
byte for byte; summary.json may differ only in timings, thread count and command line.
The beds fall under 100 g so that particles collide within a few milliseconds and the
parallel contact and force loops are exercised.
"""
import filecmp
import json
import os
import sys
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import cliutil  # noqa: E402
from cliutil import run, describe, listing, tiny_scenario, work_path, write  # noqa: E402

# 400 particles: above the size below which the DEM runs its loops serially (kParallelThreshold).
COMMON = ["--set", "container.size=[1.0e-3, 1.0e-3, 2.0e-3]", "--set", "time.end=3e-3", "--set", "gravity=[0.0, 0.0, -981.0]", "--set", "output.interval=1e-3",
          "--set", "output.plot=false"]


# A small, fast two-layer spreading run (test_restart.py uses it too): 300 particles a layer, so that
# the DEM's loops run in parallel (above kParallelThreshold = 256 particles) from the first heap on;
# 10 g so that the heaps fall in a millisecond; a short plate and a fast blade (0.5 m/s) so that a
# layer takes 1.4 ms (Δt 1e-7 s: the faster blade lowers the stable step). tests/cli/test_spreading.py checks the layer figures at its own sizes.
SPREADING_SMALL = ["--set", "powder.count=300", "--set", "plate.length=0.4e-3", "--set", "supply.length=0.2e-3",
                   "--set", "supply.settle_time=3e-4", "--set", "supply.settle_speed=0.05", "--set", "blade.speed=0.5",
                   "--set", "blade.overrun=0.05e-3", "--set", "layers.rest_time=2e-4", "--set", "metrics.margin=0.03e-3",
                   "--set", "material.youngs_modulus_scale=1e-4", "--set", "time.dt=1.0e-7",
                   "--set", "gravity=[0.0, 0.0, -98.1]", "--set", "output.interval=1e-3",
                   "--set", "output.series_interval=2e-4", "--set", "output.plot=false"]


class SameResultsForAnyThreadCount(unittest.TestCase):
    def compare(self, name, extra_sets=()):
        scenario = write(work_path(name + ".toml"), tiny_scenario(count=400))
        outs = {}
        for threads in (1, 2):
            out = work_path(f"out_{name}_j{threads}")
            proc = run(["-q", "run", os.path.basename(scenario), "--out", out, "--threads", str(threads)]
                       + COMMON + list(extra_sets))
            self.assertEqual(proc.returncode, 0, describe(proc))
            outs[threads] = out
        a, b = outs[1], outs[2]
        files_a, files_b = listing(a), listing(b)
        self.assertEqual(files_a, files_b)
        vtus = [f for f in files_a if f.endswith(".vtu")]
        self.assertEqual(len(vtus), 4, files_a)  # t = 0, 1, 2, 3 ms
        for f in ["particles.csv", "series.csv", "particles.pvd", "scenario.resolved.toml"] + vtus:
            self.assertTrue(filecmp.cmp(os.path.join(a, f), os.path.join(b, f), shallow=False),
                            f"{f} differs between --threads 1 and --threads 2 ({a} vs {b})")
        with open(os.path.join(a, "summary.json")) as f:
            sa = json.load(f)
        with open(os.path.join(b, "summary.json")) as f:
            sb = json.load(f)
        self.assertEqual(sa["run"]["threads"], 1)
        self.assertEqual(sb["run"]["threads"], 2)
        for part in ["result", "energy", "output", "scenario", "slmsim"]:
            self.assertEqual(sa[part], sb[part], f"summary.json [{part}] differs between thread counts")
        # The comparison means something only if particles actually touched.
        self.assertGreater(sa["result"]["contacts"], 0, "no contacts: the determinism check is too weak")
        return sa

    def test_plane_walls(self):
        s = self.compare("planes")
        self.assertGreater(s["result"]["wall_contacts"], 0)

    def test_wall_particles_and_tsuji_damping(self):
        s = self.compare("wall_particles", ["--set", 'container.walls="particles"', "--set", 'contact.damping="tsuji"'])
        self.assertGreater(s["result"]["wall_particles"], 0)

    def test_same_threads_twice(self):
        # A rerun with the same thread count is identical too (no hidden state, time or address dependence).
        scenario = write(work_path("twice.toml"), tiny_scenario())
        outs = []
        for k in range(2):
            out = work_path(f"out_twice_{k}")
            proc = run(["-q", "run", os.path.basename(scenario), "--out", out, "--threads", "2"] + COMMON)
            self.assertEqual(proc.returncode, 0, describe(proc))
            outs.append(out)
        for f in ["particles.csv", "series.csv"]:
            self.assertTrue(filecmp.cmp(os.path.join(outs[0], f), os.path.join(outs[1], f), shallow=False), f)

    def test_seed_changes_the_bed(self):
        # Sanity check for the comparisons above: a different seed gives a different bed.
        scenario = write(work_path("seeded.toml"), tiny_scenario(end=1e-4))
        outs = []
        for seed in (3, 4):
            out = work_path(f"out_seed_{seed}")
            proc = run(["-q", "run", os.path.basename(scenario), "--out", out, "--threads", "1",
                        "--set", f"seed={seed}", "--set", "output.plot=false"])
            self.assertEqual(proc.returncode, 0, describe(proc))
            outs.append(out)
        self.assertFalse(filecmp.cmp(os.path.join(outs[0], "particles.csv"), os.path.join(outs[1], "particles.csv"),
                                     shallow=False))


class TrackSameResultsForAnyThreadCount(unittest.TestCase):
    """kind = "track" (issue 19) at tiny size: every output file but the timings is the same for 1 and 2
    threads."""

    def test_track(self):
        track = os.path.join(cliutil.SOURCE, "scenarios", "track.toml")
        sets = ["--set", "discretisation.resolution=2.5", "--set", "time.end=6e-6", "--set", "output.interval=2e-6",
                "--set", "output.plot=false", "--set", "rays.per_set=200", "--set", "dirichlet.below_z=-23.9e-6"]
        outs = {}
        for threads in (1, 2):
            out = work_path(f"out_track_j{threads}")
            proc = run(["-q", "run", track, "--out", out, "--threads", str(threads)] + sets, timeout=300)
            self.assertEqual(proc.returncode, 0, describe(proc))
            outs[threads] = out
        a, b = outs[1], outs[2]
        files = listing(a)
        self.assertEqual(files, listing(b))
        for f in [f for f in files if f != "summary.json"]:
            self.assertTrue(filecmp.cmp(os.path.join(a, f), os.path.join(b, f), shallow=False), f)
        with open(os.path.join(a, "summary.json")) as f:
            sa = json.load(f)
        with open(os.path.join(b, "summary.json")) as f:
            sb = json.load(f)
        for part in ["result", "energy", "mass", "layer", "discretisation"]:
            self.assertEqual(sa[part], sb[part], part)
        self.assertGreater(sa["energy"]["absorbed"], 0.0)


class SpreadingSameForAnyThreadCount(unittest.TestCase):
    """kind = "spreading": two layers (a heap, a blade pass, the overflow removed, a second heap), with
    the law with history (JKR, Mindlin, EPSD) and a moving wall, give the same files for 1 and 2 threads."""

    def test_two_layers(self):
        scenario = os.path.join(cliutil.SOURCE, "scenarios", "spreading.toml")
        outs = []
        for threads in (1, 2):
            out = work_path(f"out_spreading_j{threads}")
            proc = run(["-q", "run", scenario, "--out", out, "--threads", str(threads)] + SPREADING_SMALL, timeout=600)
            self.assertEqual(proc.returncode, 0, describe(proc))
            outs.append(out)
        a, b = outs
        self.assertEqual(listing(a), listing(b))
        for f in ["particles.csv", "series.csv", "layers.csv", "layer_01_maps.csv", "layer_02_maps.csv",
                  "particles.pvd"] + [f for f in listing(a) if f.endswith(".vtu")]:
            self.assertTrue(filecmp.cmp(os.path.join(a, f), os.path.join(b, f), shallow=False),
                            f"{f} differs between --threads 1 and --threads 2 ({a} vs {b})")
        with open(os.path.join(a, "summary.json")) as f:
            sa = json.load(f)
        self.assertGreater(sa["layers"]["layer_02"]["particles"], 0)


if __name__ == "__main__":
    cliutil.main()
