#!/usr/bin/env python3
"""Bad input must stop slmsim with exit status 2 and a message a user can act on.

Each case writes a small scenario into the work folder and runs `slmsim check FILE`
and/or `slmsim run FILE --out DIR`. It asserts exit status 2, that stderr names the
file, the key path and (where the key is in the file) the line, and that the run left
no output at all in its out folder (no summary.json, no partial file).
"""
import os
import sys
import tomllib
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import cliutil  # noqa: E402
from cliutil import run, describe, listing, tiny_scenario, work_path, write  # noqa: E402


class BadInputBase(unittest.TestCase):
    def scenario(self, name, text):
        return write(work_path(name + ".toml"), text)

    def assert_bad(self, proc, *needles):
        """Exit status 2, and every needle (a string) appears in stderr."""
        self.assertEqual(proc.returncode, 2, "expected exit status 2 (bad input)" + describe(proc))
        for n in needles:
            self.assertIn(n, proc.stderr, f"stderr should mention {n!r}" + describe(proc))
        self.assertNotIn("internal error", proc.stderr, describe(proc))

    def assert_no_output(self, out):
        files = listing(out)
        self.assertEqual(files, [], f"a run stopped by bad input left files in {out}")

    def check_and_run(self, name, text, *needles, line=None):
        """`check` and `run` both fail with status 2 naming the file (and line) and `needles`."""
        path = self.scenario(name, text)
        fname = os.path.basename(path)
        where = f"{fname}:{line}:" if line is not None else fname
        self.assert_bad(run(["check", fname]), where, *needles)
        out = work_path("out_" + name)
        self.assert_bad(run(["run", fname, "--out", out]), where, *needles)
        self.assertFalse(os.path.exists(os.path.join(out, "summary.json")))
        self.assert_no_output(out)


class TomlAndSchema(BadInputBase):
    def test_malformed_toml_reports_line(self):
        text = 'kind = "powder_bed"\n[powder]\ncount = 30\nr_min = = 3\n'
        self.check_and_run("malformed", text, "malformed TOML", line=4)

    def test_duplicate_key_is_malformed(self):
        text = '[powder]\ncount = 30\ncount = 31\n'
        self.check_and_run("duplicate", text, "malformed TOML", line=3)

    def test_unknown_top_level_key(self):
        text = tiny_scenario().replace('seed = 3\n', 'seed = 3\nsed = 4\n')
        line = text.splitlines().index("sed = 4") + 1
        self.check_and_run("unknown_top", text, "unknown key 'sed'", "accepted here", "seed", line=line)

    def test_unknown_top_level_table(self):
        text = tiny_scenario(extra="\n[laser]\npower = 100.0\n")
        self.check_and_run("unknown_table", text, "unknown key 'laser'")

    def test_unknown_nested_key(self):
        text = tiny_scenario().replace("r_min = 60e-6\n", "r_min = 60e-6\nradius_min = 50e-6\n")
        line = text.splitlines().index("radius_min = 50e-6") + 1
        self.check_and_run("unknown_nested", text, "powder.radius_min", "accepted here", "r_min", line=line)

    def test_key_of_an_unselected_model_is_unknown(self):
        # restitution belongs to contact.damping = "tsuji"; with the default "thesis" it is unused.
        text = tiny_scenario(extra="\n[contact]\nrestitution = 0.5\n")
        self.check_and_run("unused_key", text, "contact.restitution")

    def test_string_for_a_number(self):
        text = tiny_scenario().replace("r_min = 60e-6", 'r_min = "sixty microns"')
        line = text.splitlines().index('r_min = "sixty microns"') + 1
        self.check_and_run("wrong_type", text, "powder.r_min", "a string", "positive number", line=line)

    def test_float_for_an_integer(self):
        text = tiny_scenario().replace("count = 40", "count = 40.0")
        line = text.splitlines().index("count = 40.0") + 1
        self.check_and_run("float_count", text, "powder.count", "integer", line=line)

    def test_number_for_a_table(self):
        text = 'kind = "powder_bed"\npowder = 3\n'
        self.check_and_run("number_for_table", text, "'powder'", "table", line=2)

    def test_wrong_array_length(self):
        text = tiny_scenario().replace("size = [0.4e-3, 0.4e-3, 1.5e-3]", "size = [0.4e-3, 0.4e-3]")
        line = text.splitlines().index("size = [0.4e-3, 0.4e-3]") + 1
        self.check_and_run("size_len", text, "container.size", "3 numbers", line=line)

    def test_nan_is_rejected(self):
        text = tiny_scenario().replace("dt = 1e-7", "dt = nan")
        line = text.splitlines().index("dt = nan") + 1
        self.check_and_run("nan_dt", text, "time.dt", "finite", line=line)

    def test_zero_radius(self):
        text = tiny_scenario().replace("r_min = 60e-6", "r_min = 0.0")
        line = text.splitlines().index("r_min = 0.0") + 1
        self.check_and_run("zero_radius", text, "powder.r_min", "positive", line=line)

    def test_negative_radius(self):
        text = tiny_scenario().replace("r_max = 70e-6", "r_max = -70e-6")
        line = text.splitlines().index("r_max = -70e-6") + 1
        self.check_and_run("negative_radius", text, "powder.r_max", "positive", line=line)

    def test_r_min_above_r_max(self):
        text = tiny_scenario().replace("r_min = 60e-6", "r_min = 80e-6")
        line = text.splitlines().index("r_min = 80e-6") + 1
        self.check_and_run("r_min_gt_r_max", text, "powder.r_min", "r_max", line=line)

    def test_zero_count(self):
        text = tiny_scenario(count=0)
        line = text.splitlines().index("count = 0") + 1
        self.check_and_run("zero_count", text, "powder.count", "out of range", line=line)

    def test_more_particles_than_fit(self):
        text = tiny_scenario(count=5000)
        line = text.splitlines().index("count = 5000") + 1
        self.check_and_run("too_many", text, "powder.count", "do not fit", "container.size", line=line)

    def test_default_count_too_many_for_small_container(self):
        # powder.count not given: the default (1608) does not fit; the key is still named.
        text = tiny_scenario().replace("count = 40\n", "")
        self.check_and_run("too_many_default", text, "powder.count", "do not fit")

    def test_container_narrower_than_a_particle(self):
        text = tiny_scenario().replace("size = [0.4e-3, 0.4e-3, 1.5e-3]", "size = [0.1e-3, 0.4e-3, 1.5e-3]")
        line = text.splitlines().index("size = [0.1e-3, 0.4e-3, 1.5e-3]") + 1
        self.check_and_run("narrow", text, "container.size", "diameter", line=line)

    def test_unstable_time_step(self):
        text = 'kind = "powder_bed"\n[material]\npreset = "iron"\n[time]\ndt = 1e-6\n'
        self.check_and_run("unstable_dt", text, "time.dt", "stable limit", "allow_unstable_dt", line=5)

    def test_allow_unstable_dt_lets_check_pass(self):
        text = 'kind = "powder_bed"\n[material]\npreset = "iron"\n[time]\ndt = 1e-6\nallow_unstable_dt = true\n'
        path = self.scenario("unstable_dt_allowed", text)
        proc = run(["check", os.path.basename(path)])
        self.assertEqual(proc.returncode, 0, describe(proc))
        self.assertIn("allow_unstable_dt = true", proc.stdout)
        self.assertIn("valid powder_bed scenario", proc.stderr)

    def test_unknown_kind(self):
        text = tiny_scenario().replace('kind = "powder_bed"', 'kind = "sintering"')
        line = text.splitlines().index('kind = "sintering"') + 1
        self.check_and_run("unknown_kind", text, "'kind'", "sintering", "powder_bed", line=line)

    def test_unknown_material_preset(self):
        text = tiny_scenario().replace('preset = "iron"', 'preset = "gold"')
        line = text.splitlines().index('preset = "gold"') + 1
        self.check_and_run("unknown_preset", text, "material.preset", "gold", "iron", "316L", line=line)

    def test_unknown_choice_value(self):
        text = tiny_scenario().replace('distribution = "uniform"', 'distribution = "weibull"')
        line = text.splitlines().index('distribution = "weibull"') + 1
        self.check_and_run("unknown_dist", text, "powder.distribution", "weibull", "lognormal", line=line)

    def test_file_source_without_file(self):
        text = tiny_scenario().replace('distribution = "uniform"', 'distribution = "uniform"\nsource = "file"')
        self.check_and_run("file_source_no_file", text, "powder.file")


class ParticleFileAndStaleOutputs(BadInputBase):
    # Regression tests of a fixed bug: the particle file of powder.source = "file" was opened only
    # when the run started, after the out folder had been created, so `slmsim check` accepted a
    # missing or malformed powder.file, `slmsim run` left scenario.resolved.toml behind, and the
    # message named neither the key nor the scenario file. The file is now read at validation.
    def file_scenario(self, name, particle_file):
        text = tiny_scenario().replace('distribution = "uniform"',
                                       f'distribution = "uniform"\nsource = "file"\nfile = "{particle_file}"')
        return self.scenario(name, text)

    def _check_bad_particle_file(self, name, particle_file, *needles):
        path = self.file_scenario(name, particle_file)
        fname = os.path.basename(path)
        out = work_path("out_" + name)
        proc = run(["run", fname, "--out", out])
        self.assert_bad(proc, os.path.basename(particle_file), *needles)
        self.assert_no_output(out)  # fails today: scenario.resolved.toml is left behind
        self.assert_bad(run(["check", fname]), "powder.file", os.path.basename(particle_file))  # check passes today

    def test_missing_particle_file(self):
        self._check_bad_particle_file("missing_particle_file", work_path("no_such_particles.csv"), "powder.file")

    def test_malformed_particle_file(self):
        bad = write(work_path("bad_particles.csv"), "this is not a particle file\n")
        self._check_bad_particle_file("malformed_particle_file", bad, "header")

    def test_invalid_rerun_leaves_the_earlier_run_untouched(self):
        # Decision (docs/architecture.md): a scenario that fails validation (exit 2) writes nothing and
        # removes nothing, so an earlier complete run in the same folder stays complete and consistent.
        # A run that starts and then stops (physics guard, exit 3) removes the earlier outputs first
        # (next test).
        out = work_path("out_rerun")
        good = self.scenario("rerun_good", tiny_scenario())
        proc = run(["-q", "run", os.path.basename(good), "--out", out])
        self.assertEqual(proc.returncode, 0, describe(proc))
        with open(os.path.join(out, "scenario.resolved.toml")) as f:
            resolved_before = f.read()
        with open(os.path.join(out, "summary.json")) as f:
            summary_before = f.read()
        bad = self.file_scenario("rerun_bad", work_path("no_such_particles.csv"))
        proc = run(["-q", "run", os.path.basename(bad), "--out", out])
        self.assertEqual(proc.returncode, 2, describe(proc))
        with open(os.path.join(out, "scenario.resolved.toml")) as f:
            self.assertEqual(f.read(), resolved_before, "an invalid scenario must not touch the output folder")
        with open(os.path.join(out, "summary.json")) as f:
            self.assertEqual(f.read(), summary_before)

    def test_physics_guard_exit_3_does_not_leave_a_stale_summary(self):
        # The same regression with a physics guard (exit 3): an unstable Δt explicitly allowed.
        out = work_path("out_rerun_physics")
        good = self.scenario("rerun_physics", tiny_scenario())
        fname = os.path.basename(good)
        proc = run(["-q", "run", fname, "--out", out])
        self.assertEqual(proc.returncode, 0, describe(proc))
        # The folder holds a complete run: replacing it needs --overwrite (issue 15), which keeps the
        # earlier result in previous_run/ since the new run does not complete.
        proc = run(["-q", "run", fname, "--out", out, "--overwrite", "--set", "time.dt=1e-5", "--set",
                    "time.allow_unstable_dt=true"])
        self.assertEqual(proc.returncode, 3, "expected exit status 3 (physics guard)" + describe(proc))
        self.assertTrue(os.path.exists(os.path.join(out, "previous_run", "summary.json")))
        self.assertIn("overlap", proc.stderr)
        # The failing state is kept: a diagnostic frame and a checkpoint.
        self.assertTrue(os.path.exists(os.path.join(out, "diagnostic.vtu")))
        self.assertTrue(any(f.startswith("checkpoint_") for f in os.listdir(out)))
        self.assertFalse(os.path.exists(os.path.join(out, "summary.json")),
                         "a stale summary.json from the earlier run survived a run stopped by a physics guard")


class Overrides(BadInputBase):
    def setUp(self):
        self.path = os.path.basename(self.scenario("override_base", tiny_scenario()))

    def both(self, assignment, *needles):
        self.assert_bad(run(["check", self.path, "--set", assignment]), *needles)
        out = work_path("out_set_" + str(abs(hash(assignment))))
        self.assert_bad(run(["run", self.path, "--out", out, "--set", assignment]), *needles)
        self.assert_no_output(out)

    def test_set_without_equals(self):
        self.both("time.dt", "--set", "time.dt", "key=value")

    def test_set_with_empty_key(self):
        self.both("=1e-8", "--set", "key=value")

    def test_set_with_empty_component(self):
        self.both("time..dt=1e-8", "--set", "time..dt", "empty key component")

    def test_set_below_a_value(self):
        self.both("time.dt.x=1", "--set", "not a table")

    def test_set_unknown_key(self):
        self.both("powder.radius_min=1e-5", "powder.radius_min", "unknown key")

    def test_set_wrong_type(self):
        self.both("time.dt=fast", "time.dt", "a string")

    def test_set_unstable_dt(self):
        self.both("time.dt=1e-5", "time.dt", "stable limit")

    def test_set_good_value_passes(self):
        proc = run(["check", self.path, "--set", "time.dt=5e-8"])
        self.assertEqual(proc.returncode, 0, describe(proc))
        self.assertEqual(tomllib.loads(proc.stdout)["time"]["dt"], 5e-8)


class CommandLine(BadInputBase):
    def setUp(self):
        self.path = os.path.basename(self.scenario("cli_base", tiny_scenario()))

    def test_out_below_a_regular_file(self):
        # Tests run as root: permission bits would not stop a write, a file in the path does.
        blocker = write(work_path("a_regular_file"), "not a folder\n")
        out = os.path.join(blocker, "sub")
        proc = run(["run", self.path, "--out", out])
        self.assert_bad(proc, "a_regular_file/sub", "output folder")
        self.assertTrue(os.path.isfile(blocker))
        with open(blocker) as f:
            self.assertEqual(f.read(), "not a folder\n")
        self.assertEqual([p for p in os.listdir(cliutil.WORK) if p.startswith("a_regular_file") and p != "a_regular_file"],
                         [])

    def test_out_is_a_regular_file(self):
        blocker = write(work_path("another_regular_file"), "keep me\n")
        proc = run(["run", self.path, "--out", blocker])
        self.assert_bad(proc, "another_regular_file", "output folder")
        with open(blocker) as f:
            self.assertEqual(f.read(), "keep me\n")

    def test_missing_scenario_file_check(self):
        proc = run(["check", "no_such_scenario.toml"])
        self.assert_bad(proc, "no_such_scenario.toml", "cannot open")

    def test_missing_scenario_file_run(self):
        out = work_path("out_missing_scenario")
        proc = run(["run", "no_such_scenario.toml", "--out", out])
        self.assert_bad(proc, "no_such_scenario.toml", "cannot open")
        self.assertFalse(os.path.exists(out), "the out folder was created for a scenario that does not exist")

    def test_scenario_path_is_a_folder(self):
        # Regression test of a fixed bug: std::ifstream opens a folder without error on Linux and
        # reads no text, which parsed as an empty table, so `slmsim check DIR` called a folder a valid
        # powder_bed scenario. Expected: exit 2, "DIR: cannot open/read the scenario file".
        os.makedirs(work_path("a_folder.toml"), exist_ok=True)
        proc = run(["check", "a_folder.toml"])
        self.assertEqual(proc.returncode, 2, describe(proc))
        self.assertIn("a_folder.toml", proc.stderr)

    def test_check_needs_a_file(self):
        proc = run(["check"])
        self.assertEqual(proc.returncode, 2, describe(proc))

    def test_threads_out_of_range(self):
        out = work_path("out_threads0")
        proc = run(["run", self.path, "--threads", "0", "--out", out])
        self.assertEqual(proc.returncode, 2, describe(proc))
        self.assertIn("--threads", proc.stderr)
        self.assertFalse(os.path.exists(out))

    def test_unknown_option(self):
        proc = run(["run", self.path, "--bogus"])
        self.assertEqual(proc.returncode, 2, describe(proc))
        self.assertIn("--bogus", proc.stderr)

    def test_no_subcommand(self):
        proc = run([])
        self.assertEqual(proc.returncode, 2, describe(proc))

    def test_unknown_subcommand(self):
        proc = run(["frobnicate"])
        self.assertEqual(proc.returncode, 2, describe(proc))


if __name__ == "__main__":
    cliutil.main()
