#!/usr/bin/env python3
"""Checkpoint and restart (issue 7).

- N steps in one go give bit-identical results to N/2 steps, a checkpoint and N/2 more after a
  restart in a new process (also with a different thread count).
- SIGINT writes a checkpoint, exits 130 with a message saying how to resume; the resumed run ends
  bit-identical to the uninterrupted one.
- SIGKILL while a checkpoint is being written: resume falls back to the previous checkpoint.
- A corrupt newest checkpoint is rejected with a clear message and the previous one is used.
- An edited scenario.resolved.toml is refused on resume (exit 2).
"""
import json
import os
import signal
import subprocess
import sys
import time
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import cliutil  # noqa: E402
from cliutil import run, describe, tiny_scenario, work_path, write  # noqa: E402

SETS = ["--set", "container.size=[1.0e-3, 1.0e-3, 2.0e-3]", "--set", "gravity=[0.0, 0.0, -981.0]",
        "--set", "time.end=4e-3", "--set", "settle.enabled=false", "--set", "output.interval=1e-3",
        "--set", "output.plot=false"]
STEPS = 40000


def read(path):
    with open(path, "rb") as f:
        return f.read()


class Restart(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.scenario = write(work_path("restart.toml"), tiny_scenario(count=400))
        cls.full = work_path("full")
        proc = run(["-q", "run", cls.scenario, "--out", cls.full] + SETS)
        assert proc.returncode == 0, describe(proc)

    def assert_same_as_full(self, out):
        for name in ("particles.csv", "series.csv", "particles.pvd"):
            self.assertEqual(read(os.path.join(self.full, name)), read(os.path.join(out, name)), name)
        vtus = sorted(f for f in os.listdir(self.full) if f.endswith(".vtu"))
        self.assertEqual(vtus, sorted(f for f in os.listdir(out) if f.endswith(".vtu")))
        for v in vtus:
            self.assertEqual(read(os.path.join(self.full, v)), read(os.path.join(out, v)), v)

    def test_split_run_is_bit_identical(self):
        for threads in ("1", "2"):
            out = work_path("split" + threads)
            proc = run(["-q", "run", self.scenario, "--out", out, "--stop-at-step", str(STEPS // 2)] + SETS)
            self.assertEqual(proc.returncode, 0, describe(proc))
            self.assertIn("resume with: slmsim resume", proc.stderr)
            self.assertFalse(os.path.exists(os.path.join(out, "summary.json")))
            proc = run(["-q", "resume", out, "--threads", threads])
            self.assertEqual(proc.returncode, 0, describe(proc))
            self.assertTrue(os.path.exists(os.path.join(out, "summary.json")))
            self.assert_same_as_full(out)

    def test_sigint_writes_checkpoint_and_resume_finishes_identically(self):
        # Interrupted as soon as the first frame is written (the signal handler is installed by
        # then); the uninterrupted reference is the class's full run.
        out = work_path("sigint")
        p = subprocess.Popen([cliutil.SLMSIM, "-q", "run", self.scenario, "--out", out] + SETS,
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        deadline = time.time() + 120
        while time.time() < deadline and not os.path.exists(os.path.join(out, "particles_000000.vtu")):
            time.sleep(0.02)
        p.send_signal(signal.SIGINT)
        _, err = p.communicate(timeout=120)
        self.assertEqual(p.returncode, 130, err)
        self.assertIn("interrupted by signal 2", err)
        self.assertIn("resume with: slmsim resume", err)
        proc = run(["-q", "resume", out])
        self.assertEqual(proc.returncode, 0, describe(proc))
        self.assert_same_as_full(out)

    def test_sigkill_during_checkpoint_write_falls_back_to_previous(self):
        out = work_path("sigkill")
        env = dict(os.environ, SLMSIM_TEST_CHECKPOINT_PAUSE="30")
        p = subprocess.Popen([cliutil.SLMSIM, "-q", "run", self.scenario, "--out", out] + SETS
                             + ["--set", "checkpoint.every_steps=10000"], env=env,
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        deadline = time.time() + 300  # generous: a loaded machine may take minutes
        while time.time() < deadline:  # wait for the second checkpoint to be half written
            # (the first one's own atomic write also passes through a .tmp for a moment: wait until
            # it is complete, or the kill can land inside it)
            files = os.listdir(out) if os.path.isdir(out) else []
            if "checkpoint_000000010000.bin" in files and any(f.endswith(".bin.tmp") for f in files):
                break
            time.sleep(0.05)
        p.send_signal(signal.SIGKILL)
        p.communicate()
        files = sorted(os.listdir(out))
        self.assertIn("checkpoint_000000010000.bin", files)
        self.assertTrue(any(f.endswith(".bin.tmp") for f in files), files)
        proc = run(["-q", "resume", out])
        self.assertEqual(proc.returncode, 0, describe(proc))
        self.assert_same_as_full(out)

    def test_corrupt_newest_checkpoint_is_rejected(self):
        out = work_path("corrupt")
        proc = run(["-q", "run", self.scenario, "--out", out, "--stop-at-step", "30000"] + SETS
                   + ["--set", "checkpoint.every_steps=10000"])
        self.assertEqual(proc.returncode, 0, describe(proc))
        newest = os.path.join(out, "checkpoint_000000030000.bin")
        data = bytearray(read(newest))
        data[len(data) // 2] ^= 0xFF
        with open(newest, "wb") as f:
            f.write(data)
        proc = run(["resume", out])
        self.assertEqual(proc.returncode, 0, describe(proc))
        self.assertIn("checksum mismatch", proc.stderr)
        self.assertIn("previous checkpoint", proc.stderr)
        self.assert_same_as_full(out)
        # Truncated too: both corrupt -> clear error, exit 2.
        out2 = work_path("truncated")
        proc = run(["-q", "run", self.scenario, "--out", out2, "--stop-at-step", "10000"] + SETS)
        self.assertEqual(proc.returncode, 0, describe(proc))
        ck = os.path.join(out2, "checkpoint_000000010000.bin")
        with open(ck, "r+b") as f:
            f.truncate(os.path.getsize(ck) // 3)
        proc = run(["resume", out2])
        self.assertEqual(proc.returncode, 2, describe(proc))
        self.assertIn("truncated", proc.stderr)
        self.assertIn("no valid checkpoint", proc.stderr)

    def test_edited_scenario_is_refused(self):
        out = work_path("edited")
        proc = run(["-q", "run", self.scenario, "--out", out, "--stop-at-step", "1000"] + SETS)
        self.assertEqual(proc.returncode, 0, describe(proc))
        with open(os.path.join(out, "scenario.resolved.toml"), "a") as f:
            f.write("\n# edited\n")
        proc = run(["resume", out])
        self.assertEqual(proc.returncode, 2, describe(proc))
        self.assertIn("changed after the checkpoint", proc.stderr)

    def test_laser_dem_with_rays_in_flight_is_bit_identical(self):
        # Reduced-speed rays: at the checkpoint hundreds of rays are in flight between particles.
        track = os.path.join(cliutil.SOURCE, "scenarios", "laser_dem_track.toml")
        sets = ["--set", "output.plot=false", "--set", "output.interval=2e-4", "--set", "time.end=9e-4",
                "--set", "beam.duration=9e-4"]
        full, split = work_path("track_full"), work_path("track_split")
        proc = run(["-q", "run", track, "--out", full, "--threads", "1"] + sets, timeout=600)
        self.assertEqual(proc.returncode, 0, describe(proc))
        proc = run(["-q", "run", track, "--out", split, "--stop-at-step", "450", "--threads", "2"] + sets, timeout=600)
        self.assertEqual(proc.returncode, 0, describe(proc))
        proc = run(["resume", split, "--threads", "1"], timeout=600)
        self.assertEqual(proc.returncode, 0, describe(proc))
        self.assertRegex(proc.stderr, r"[1-9][0-9]* rays in flight")
        for name in ["series.csv", "particles.pvd"] + sorted(f for f in os.listdir(full) if f.endswith(".vtu")):
            self.assertEqual(read(os.path.join(full, name)), read(os.path.join(split, name)), name)

    def test_resume_without_checkpoint(self):
        # A folder with the scenario but no checkpoint (and no summary.json: not a complete run).
        empty = work_path("no_checkpoint")
        os.makedirs(empty, exist_ok=True)
        with open(os.path.join(self.full, "scenario.resolved.toml")) as f:
            write(os.path.join(empty, "scenario.resolved.toml"), f.read())
        proc = run(["resume", empty])
        self.assertEqual(proc.returncode, 2, describe(proc))
        self.assertIn("no checkpoint", proc.stderr)
        # The complete run itself is not resumed (issue 15).
        proc = run(["resume", self.full])
        self.assertEqual(proc.returncode, 2, describe(proc))
        self.assertIn("nothing to resume", proc.stderr)


class OtmRestart(unittest.TestCase):
    """OTM thermal (issue 5/7): rays in flight (reduced speed) and energy waiting in the temporal
    spreading buffer across the checkpoint."""
    SETS = ["--set", "body.spacing=5e-6", "--set", "time.dt=1e-5", "--set", "time.end=6e-4",
            "--set", "beam.duration=6e-4", "--set", "rays.set_interval=1e-5", "--set", "rays.speed_reduction=3e6",
            "--set", "output.interval=2e-4", "--set", "output.plot=false",
            "--set", "rays.spread_steps=3", "--set", "rays.spread_radius=6e-6"]  # §5 spreading buffer too

    def test_otm_thermal_split_run_is_bit_identical(self, extra=(), name="otm"):
        table1 = os.path.join(cliutil.SOURCE, "scenarios", "otm_table1.toml")
        full, split = work_path(name + "_full"), work_path(name + "_split")
        sets = self.SETS + list(extra)
        proc = run(["-q", "run", table1, "--out", full, "--threads", "1"] + sets, timeout=300)
        self.assertEqual(proc.returncode, 0, describe(proc))
        proc = run(["-q", "run", table1, "--out", split, "--stop-at-step", "25", "--threads", "2"] + sets,
                   timeout=300)
        self.assertEqual(proc.returncode, 0, describe(proc))
        self.assertIn("resume with: slmsim resume", proc.stderr)
        self.assertFalse(os.path.exists(os.path.join(split, "summary.json")))
        proc = run(["resume", split, "--threads", "1"], timeout=300)
        self.assertEqual(proc.returncode, 0, describe(proc))
        self.assertRegex(proc.stderr, r"[1-9][0-9]* rays in flight")
        vtus = sorted(f for f in os.listdir(full) if f.endswith(".vtu"))
        self.assertEqual(len(vtus), 4)
        for name in ["series.csv", "points.pvd"] + vtus:
            self.assertEqual(read(os.path.join(full, name)), read(os.path.join(split, name)), name)

    def test_otm_thermal_indicator_surface_split_run_is_bit_identical(self):
        # rays.surface = "indicator" with the reflections followed: the surface points and normals
        # are rebuilt on resume, the rays in flight continue.
        self.test_otm_thermal_split_run_is_bit_identical(
            ["--set", "rays.surface=indicator", "--set", "rays.absorb_first_hit_only=false"], "otm_indicator")

    def test_otm_thermal_sigterm_checkpoints(self):
        table1 = os.path.join(cliutil.SOURCE, "scenarios", "otm_table1.toml")
        out = work_path("otm_sigterm")
        p = subprocess.Popen([cliutil.SLMSIM, "-q", "run", table1, "--out", out] + self.SETS
                             + ["--set", "time.end=1.0"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        deadline = time.time() + 60
        while time.time() < deadline and not os.path.exists(os.path.join(out, "points_000000.vtu")):
            time.sleep(0.1)
        time.sleep(0.5)
        p.send_signal(signal.SIGTERM)
        _, err = p.communicate(timeout=60)
        self.assertEqual(p.returncode, 128 + signal.SIGTERM, err)
        self.assertIn("resume with: slmsim resume", err)
        self.assertTrue(any(f.startswith("checkpoint_") for f in os.listdir(out)))


class OtmFusionRestart(unittest.TestCase):
    """OTM fusion (issue 6): the thermo-mechanical solver's state (nodes, points, F, surface areas,
    velocities, ledgers), the ray tracer and the statistics across a checkpoint."""
    SETS = ["--set", "time.end=3e-5", "--set", "output.interval=1e-5", "--set", "output.plot=false",
            "--set", "beam.power=9.0"]

    def test_otm_fusion_split_run_is_bit_identical(self, extra=(), name="fusion"):
        with open(os.path.join(cliutil.SOURCE, "scenarios", "otm_fusion.toml")) as f:
            text = f.read()
        single = write(work_path(name + "_single.toml"), text[:text.index("[sweep]")])  # one run, no sweep
        full, split = work_path(name + "_full"), work_path(name + "_split")
        sets = self.SETS + list(extra)
        proc = run(["-q", "run", single, "--out", full, "--threads", "1"] + sets, timeout=300)
        self.assertEqual(proc.returncode, 0, describe(proc))
        proc = run(["-q", "run", single, "--out", split, "--stop-at-step", "3", "--threads", "2"] + sets,
                   timeout=300)
        self.assertEqual(proc.returncode, 0, describe(proc))
        self.assertIn("resume with: slmsim resume", proc.stderr)
        self.assertFalse(os.path.exists(os.path.join(split, "summary.json")))
        proc = run(["resume", split, "--threads", "1"], timeout=300)
        self.assertEqual(proc.returncode, 0, describe(proc))
        self.assertIn("resumed at step 3", proc.stderr)
        vtus = sorted(f for f in os.listdir(full) if f.endswith(".vtu"))
        self.assertEqual(len(vtus), 4)
        for name in ["series.csv", "points.pvd"] + vtus:
            self.assertEqual(read(os.path.join(full, name)), read(os.path.join(split, name)), name)


    def test_otm_fusion_surface_physics_split_run_is_bit_identical(self):
        # Evaporation changes the point masses (checkpointed), all surface models on (issue 18).
        self.test_otm_fusion_split_run_is_bit_identical(
            ["--set", "beam.power=22.0"] + [x for m in ("evaporation", "recoil", "marangoni", "radiation", "convection")
                                             for x in ("--set", "surface_physics." + m + "=true")], "fusion_surface")

    def test_otm_droplet_split_run_is_bit_identical(self):
        two = os.path.join(cliutil.SOURCE, "scenarios", "otm_two_droplets.toml")
        sets = ["--set", "time.end=1.2e-6", "--set", "output.interval=4e-7", "--set", "output.plot=false"]
        full, split = work_path("drops_full"), work_path("drops_split")
        proc = run(["-q", "run", two, "--out", full, "--threads", "1"] + sets, timeout=300)
        self.assertEqual(proc.returncode, 0, describe(proc))
        proc = run(["-q", "run", two, "--out", split, "--stop-at-step", "3", "--threads", "2"] + sets, timeout=300)
        self.assertEqual(proc.returncode, 0, describe(proc))
        self.assertIn("resume with: slmsim resume", proc.stderr)
        proc = run(["resume", split, "--threads", "1"], timeout=300)
        self.assertEqual(proc.returncode, 0, describe(proc))
        self.assertIn("resumed at step 3", proc.stderr)
        vtus = sorted(f for f in os.listdir(full) if f.endswith(".vtu"))
        self.assertEqual(len(vtus), 4)
        for name in ["series.csv", "points.pvd"] + vtus:
            self.assertEqual(read(os.path.join(full, name)), read(os.path.join(split, name)), name)


class PlateTrackRestart(unittest.TestCase):
    """plate_track (issue 16): the thermal solver, the peak temperatures, the pool history and
    melt_pool.csv across a checkpoint; the final sections and the summary's results match too."""
    SETS = ["--set", "plate.spacing=10e-6", "--set", "output.interval=1e-4", "--set", "output.plot=false"]

    def test_plate_track_split_run_is_bit_identical(self):
        scen = os.path.join(cliutil.SOURCE, "scenarios", "plate_track_verification.toml")
        full, split = work_path("plate_full"), work_path("plate_split")
        proc = run(["-q", "run", scen, "--out", full, "--threads", "1"] + self.SETS, timeout=300)
        self.assertEqual(proc.returncode, 0, describe(proc))
        proc = run(["-q", "run", scen, "--out", split, "--stop-at-step", "23", "--threads", "2"] + self.SETS,
                   timeout=300)
        self.assertEqual(proc.returncode, 0, describe(proc))
        self.assertIn("resume with: slmsim resume", proc.stderr)
        self.assertFalse(os.path.exists(os.path.join(split, "summary.json")))
        proc = run(["resume", split, "--threads", "1"], timeout=300)
        self.assertEqual(proc.returncode, 0, describe(proc))
        self.assertIn("resumed at step 23", proc.stderr)
        vtus = sorted(f for f in os.listdir(full) if f.endswith(".vtu"))
        self.assertGreaterEqual(len(vtus), 3)
        for name in ["series.csv", "melt_pool.csv", "points.pvd", "top_view.csv", "long_section.csv",
                     "cross_section.csv"] + vtus:
            self.assertEqual(read(os.path.join(full, name)), read(os.path.join(split, name)), name)
        results = []
        for d in (full, split):
            with open(os.path.join(d, "summary.json")) as f:
                results.append(json.load(f))
        for key in ("result", "energy", "discretisation"):
            self.assertEqual(results[0][key], results[1][key], key)


class TrackRestart(unittest.TestCase):
    """kind = "track" (issue 19): the powder layer on the plate, the solver, the rays and the per-point
    statistics (melted, peak temperature) across a checkpoint, a different thread count after it."""
    SETS = ["--set", "discretisation.resolution=2.5", "--set", "time.end=8e-6", "--set", "output.interval=2e-6",
            "--set", "output.plot=false", "--set", "rays.per_set=200", "--set", "dirichlet.below_z=-23.9e-6"]

    def test_track_split_run_is_bit_identical(self):
        track = os.path.join(cliutil.SOURCE, "scenarios", "track.toml")
        full, split = work_path("powder_track_full"), work_path("powder_track_split")
        proc = run(["-q", "run", track, "--out", full, "--threads", "1"] + self.SETS, timeout=300)
        self.assertEqual(proc.returncode, 0, describe(proc))
        proc = run(["-q", "run", track, "--out", split, "--stop-at-step", "2", "--threads", "2"] + self.SETS,
                   timeout=300)
        self.assertEqual(proc.returncode, 0, describe(proc))
        self.assertIn("resume with: slmsim resume", proc.stderr)
        proc = run(["resume", split, "--threads", "1"], timeout=300)
        self.assertEqual(proc.returncode, 0, describe(proc))
        self.assertIn("resumed at step 2", proc.stderr)
        vtus = sorted(f for f in os.listdir(full) if f.endswith(".vtu"))
        self.assertEqual(len(vtus), 5)
        for name in ["series.csv", "points.pvd", "cross_sections.csv", "track_points.csv"] + vtus:
            self.assertEqual(read(os.path.join(full, name)), read(os.path.join(split, name)), name)


class SpreadingRestart(unittest.TestCase):
    """kind = "spreading": stopped in the second layer's heap (after the first layer was measured and
    its overflow removed, with moving-wall contact history), resumed with another thread count: the
    same files as the uninterrupted run."""

    def test_split_in_second_layer_is_bit_identical(self):
        from test_determinism import SPREADING_SMALL
        scenario = os.path.join(cliutil.SOURCE, "scenarios", "spreading.toml")
        full, split = work_path("spreading_full"), work_path("spreading_split")
        proc = run(["-q", "run", scenario, "--out", full, "--threads", "2"] + SPREADING_SMALL, timeout=600)
        self.assertEqual(proc.returncode, 0, describe(proc))
        with open(os.path.join(full, "summary.json")) as f:
            steps = json.load(f)["result"]["steps"]
        # Past the middle: in the second layer.
        proc = run(["-q", "run", scenario, "--out", split, "--threads", "1", "--stop-at-step", str(int(steps * 0.6))]
                   + SPREADING_SMALL, timeout=600)
        self.assertEqual(proc.returncode, 0, describe(proc))
        proc = run(["-q", "resume", split, "--threads", "2"], timeout=600)
        self.assertEqual(proc.returncode, 0, describe(proc))
        for name in ["particles.csv", "series.csv", "layers.csv", "layer_01_maps.csv", "layer_02_maps.csv",
                     "particles.pvd"]:
            self.assertEqual(read(os.path.join(full, name)), read(os.path.join(split, name)), name)


if __name__ == "__main__":
    cliutil.main()
