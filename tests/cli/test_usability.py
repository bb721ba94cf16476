#!/usr/bin/env python3
"""What a new user runs into (issue 15): every point here failed on ccf2106.

- Data loss: `resume` of a finished run and `run` into a folder with a complete run stop with exit 2
  and leave the result untouched; `run --overwrite` keeps the earlier result in previous_run/ until
  the new run is complete (also across an interruption and a resume).
- Scan paths: every exposure segment is checked against the bed (the scan-path file and line are
  named), a path longer than time.end warns on stderr and in summary.json "warnings", and
  AdditiveFOAM's header line "Mode X Y Z Power Param" is accepted.
- Messages: did-you-mean for keys, tables, kinds, models and presets; a key of another mode names
  the setting it needs; values off by an SI factor name their key and say "units are SI"; a model
  chosen with --set drops the file's other model's keys with a note; --unset; -q after the
  subcommand; a settling run's progress line estimates the time to settling.
"""
import json
import os
import sys
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import cliutil  # noqa: E402
from cliutil import describe, listing, run, tiny_scenario, work_path, write  # noqa: E402


def read(path):
    with open(path, "rb") as f:
        return f.read()


def snapshot(folder):
    """{relative path: bytes} of every file below folder."""
    return {f: read(os.path.join(folder, f)) for f in listing(folder)}


class Base(unittest.TestCase):
    def assert_bad(self, proc, *needles):
        self.assertEqual(proc.returncode, 2, "expected exit status 2 (bad input)" + describe(proc))
        for n in needles:
            self.assertIn(n, proc.stderr, f"stderr should mention {n!r}" + describe(proc))
        self.assertNotIn("internal error", proc.stderr, describe(proc))

    def ok(self, proc):
        self.assertEqual(proc.returncode, 0, describe(proc))
        return proc


class DataLoss(Base):
    def finished_run(self, name, extra=""):
        path = write(work_path(name + ".toml"),
                     tiny_scenario(end=1e-3, extra="\n[checkpoint]\nevery_steps = 4000\n" + extra))
        out = work_path("out_" + name)
        self.ok(run(["-q", "run", path, "--out", out]))
        self.assertTrue(any(f.startswith("checkpoint_") for f in os.listdir(out)), "the test needs a checkpoint")
        return path, out

    def test_resume_of_a_finished_run_is_refused_and_deletes_nothing(self):
        _path, out = self.finished_run("finished")
        before = snapshot(out)
        proc = run(["-q", "resume", out])
        self.assert_bad(proc, out, "complete", "nothing to resume", "time.end")
        self.assertEqual(snapshot(out), before, "a refused resume must leave the finished run as it was")

    def test_run_into_a_complete_folder_is_refused(self):
        path, out = self.finished_run("rerun")
        before = snapshot(out)
        proc = run(["-q", "run", path, "--out", out])
        self.assert_bad(proc, "complete run", "--overwrite")
        self.assertEqual(snapshot(out), before)

    def test_overwrite_keeps_the_earlier_result_until_the_new_one_is_complete(self):
        path, out = self.finished_run("overwrite")
        old_summary = read(os.path.join(out, "summary.json"))
        # Interrupted replacement: the earlier result is complete in previous_run/.
        proc = run(["-q", "run", path, "--out", out, "--overwrite", "--stop-at-step", "3"])
        self.assertEqual(proc.returncode, 0, describe(proc))
        self.assertFalse(os.path.exists(os.path.join(out, "summary.json")))
        prev = os.path.join(out, "previous_run")
        self.assertEqual(read(os.path.join(prev, "summary.json")), old_summary)
        for f in ["series.csv", "particles.csv", "particles.pvd", "scenario.resolved.toml"]:
            self.assertTrue(os.path.exists(os.path.join(prev, f)), f)
        # The resumed replacement completes; only then is the earlier result dropped.
        self.ok(run(["-q", "resume", out]))
        self.assertTrue(os.path.exists(os.path.join(out, "summary.json")))
        self.assertFalse(os.path.exists(prev))

    def test_resume_of_a_finished_sweep_is_refused(self):
        path = write(work_path("sweep_done.toml"),
                     tiny_scenario(count=20, end=5e-4, extra='\n[sweep]\nkey = "powder.count"\nvalues = [10, 12]\n'))
        out = work_path("out_sweep_done")
        self.ok(run(["-q", "run", path, "--out", out, "--set", "output.plot=false"]))
        before = snapshot(out)
        self.assert_bad(run(["-q", "resume", out]), "complete")
        self.assertEqual(snapshot(out), before)


BED = None


def laser_scenario(beam, end=1e-5):
    bed = os.path.join(cliutil.SOURCE, "scenarios", "data", "thesis_bed_soft.csv")
    return (f'kind = "laser_dem"\n[bed]\nfile = "{bed}"\n[beam]\n{beam}\n[rays]\nper_set = 50\n'
            f'[time]\nend = {end!r}\n[output]\nvtu = false\nplot = false\n')


class ScanPaths(Base):
    def scan(self, name, text):
        return write(work_path(name + ".txt"), text)

    def test_path_leaving_the_bed_part_way_names_file_and_line(self):
        # Starts over the bed (1 mm square), the third row runs to x = 3 mm.
        sp = self.scan("leaves", "# Mode X Y Z Power Param\n1 2e-4 5e-4 3.2e-3 0 0\n"
                                 "0 8e-4 5e-4 3.2e-3 100 0.5\n0 3e-3 5e-4 3.2e-3 100 0.5\n")
        path = write(work_path("leaves.toml"), laser_scenario(f'scan_path = "{sp}"'))
        for cmd in (["check", path], ["run", path, "--out", work_path("out_leaves")]):
            self.assert_bad(run(cmd), "beam.scan_path", "leaves.txt:4:", "off the bed")
        self.assertEqual(listing(work_path("out_leaves")), [])

    def test_path_wholly_off_the_bed_blames_the_scan_path(self):
        sp = self.scan("off", "1 5e-3 5e-3 3.2e-3 0 0\n0 6e-3 5e-3 3.2e-3 100 0.5\n")
        path = write(work_path("off.toml"), laser_scenario(f'scan_path = "{sp}"'))
        proc = run(["check", path])
        self.assert_bad(proc, "beam.scan_path", "off.txt:2:")
        self.assertNotIn("beam.focal_point", proc.stderr)

    def test_straight_track_leaving_the_bed(self):
        path = write(work_path("track_off.toml"), laser_scenario(
            "focal_point = [2e-4, 5e-4, 3.2e-3]\ntrack_end = [4e-3, 5e-4, 3.2e-3]\nspeed = 1.0"))
        self.assert_bad(run(["check", path]), "beam.track_end", "off the bed")

    def test_path_longer_than_time_end_warns_in_stderr_and_summary(self):
        # 0.5 mm at 0.2 m/s = 2.5 ms against time.end = 1e-5 s.
        sp = self.scan("long", "1 2e-4 5e-4 3.2e-3 0 0\n0 7e-4 5e-4 3.2e-3 100 0.2\n")
        path = write(work_path("long.toml"), laser_scenario(f'scan_path = "{sp}"'))
        proc = self.ok(run(["check", path]))
        self.assertIn("time.end", proc.stderr)
        self.assertIn("0.0025 s", proc.stderr)
        out = work_path("out_long")
        proc = self.ok(run(["-q", "run", path, "--out", out]))
        self.assertIn("takes 0.0025 s", proc.stderr, "the warning shows with -q too")
        with open(os.path.join(out, "summary.json")) as f:
            warnings = json.load(f)["warnings"]
        self.assertEqual(len(warnings), 1, warnings)
        self.assertIn("time.end", warnings[0])
        self.assertIn("%", warnings[0])

    def test_no_warnings_is_an_empty_list(self):
        out = work_path("out_nowarn")
        path = write(work_path("nowarn.toml"), tiny_scenario(end=5e-4))
        self.ok(run(["-q", "run", path, "--out", out, "--set", "output.plot=false"]))
        with open(os.path.join(out, "summary.json")) as f:
            self.assertEqual(json.load(f)["warnings"], [])

    def test_additivefoam_header_is_accepted(self):
        for header in ["Mode X Y Z Power Param", "Mode\tX(m)\tY(m)\tZ(m)\tPower(W)\ttParam"]:
            sp = self.scan("afoam", header + "\n1 0 0 0 0 0\n0 1e-3 0 0 200 0.5\n")
            proc = self.ok(run(["scanpath", "inspect", sp]))
            self.assertIn("segments      2", proc.stdout)

    def test_a_header_after_the_first_row_is_still_an_error(self):
        sp = self.scan("afoam_late", "1 0 0 0 0 0\nMode X Y Z Power Param\n")
        self.assert_bad(run(["scanpath", "inspect", sp]), "afoam_late.txt:2:")


class Messages(Base):
    def bad_check(self, name, text, *needles, args=()):
        path = write(work_path(name + ".toml"), text)
        self.assert_bad(run(["check", path, *args]), *needles)
        out = work_path("out_" + name)
        self.assert_bad(run(["run", path, "--out", out, *args]), *needles)
        self.assertEqual(listing(out), [])

    def test_did_you_mean_a_key(self):
        self.bad_check("typo_key", tiny_scenario().replace("r_min = 60e-6", "r_mni = 60e-6"),
                       "unknown key 'powder.r_mni'", "did you mean 'r_min'")

    def test_did_you_mean_a_table(self):
        self.bad_check("typo_table", tiny_scenario().replace("[powder]", "[powdr]"),
                       "unknown key 'powdr'", "did you mean 'powder'")

    def test_did_you_mean_a_kind_model_preset(self):
        self.bad_check("typo_kind", tiny_scenario().replace('kind = "powder_bed"', 'kind = "powder_bd"'),
                       "did you mean 'powder_bed'")
        self.bad_check("typo_preset", tiny_scenario().replace('preset = "iron"', 'preset = "iorn"'),
                       "did you mean 'iron'")
        self.bad_check("typo_model", tiny_scenario(extra='\n[contact]\ndamping = "tsuij"\n'),
                       "did you mean 'tsuji'")

    def test_no_suggestion_when_nothing_is_near(self):
        path = write(work_path("far.toml"), tiny_scenario().replace("r_min = 60e-6", "r_min = 60e-6\nqqqqqq = 1"))
        proc = run(["check", path])
        self.assert_bad(proc, "unknown key 'powder.qqqqqq'")
        self.assertNotIn("did you mean", proc.stderr)

    def test_key_of_another_mode_names_the_setting_it_needs(self):
        self.bad_check("mode_key", tiny_scenario().replace("r_max = 70e-6", "r_max = 70e-6\nmean = 65e-6"),
                       "powder.mean", "powder.distribution", '"normal" or "lognormal"', '"uniform"')

    def test_radius_off_by_an_si_factor(self):
        self.bad_check("si_radius", tiny_scenario().replace("r_min = 60e-6", "r_min = 30").replace(
            "r_max = 70e-6", "r_max = 40"), "powder.r_min", "units are SI")

    def test_container_in_mm(self):
        self.bad_check("si_container", tiny_scenario().replace("size = [0.4e-3, 0.4e-3, 1.5e-3]", "size = [1, 1, 5]"),
                       "container.size", "units are SI")

    def test_set_a_model_drops_the_other_models_keys(self):
        abs_dir = os.path.join(cliutil.SOURCE, "scenarios")
        proc = self.ok(run(["check", os.path.join(abs_dir, "absorptivity.toml"), "--set", "rays.reflectance=static"]))
        self.assertIn("ignored key 'rays.n_ratio'", proc.stderr)
        self.assertIn("reflectance = 'static'", proc.stdout)
        self.assertNotIn("n_ratio", proc.stdout.split("[rays]")[1].split("[")[0])
        # laser_dem: the same key
        proc = self.ok(run(["check", os.path.join(abs_dir, "laser_dem_track.toml"), "--set", "rays.reflectance=static"]))
        self.assertIn("ignored key 'rays.mu_ratio'", proc.stderr)
        # A typo next to it is still an error.
        self.assert_bad(run(["check", os.path.join(abs_dir, "absorptivity.toml"), "--set", "rays.reflectance=static",
                             "--set", "rays.reflectance_valeu=0.5"]), "rays.reflectance_valeu")
        # The old spelling ([reflectance] of kind = "absorptivity") names its replacement.
        self.assert_bad(run(["check", os.path.join(abs_dir, "absorptivity.toml"), "--set", "reflectance.model=static"]),
                        "'reflectance' is no longer read", "rays.reflectance")

    def test_sweep_over_models(self):
        src = os.path.join(cliutil.SOURCE, "scenarios", "absorptivity.toml")
        with open(src) as f:
            text = f.read().replace('file = "data/', f'file = "{cliutil.SOURCE}/scenarios/data/')
        path = write(work_path("sweep_models.toml"),
                     text + '\n[sweep]\nkey = "rays.reflectance"\nvalues = ["zohdi", "static", "fresnel"]\n')
        self.ok(run(["check", path]))

    def test_unset(self):
        src = os.path.join(cliutil.SOURCE, "scenarios", "absorptivity.toml")
        proc = self.ok(run(["check", src, "--unset", "rays.n_ratio", "--unset", "rays.mu_ratio",
                            "--set", "rays.reflectance=fresnel"]))
        self.assertIn("reflectance = 'fresnel'", proc.stdout)
        self.assert_bad(run(["check", src, "--unset", "rays.n_ratoi"]), "n_ratoi", "did you mean 'n_ratio'")

    def test_quiet_after_the_subcommand(self):
        path = write(work_path("quiet.toml"), tiny_scenario(end=5e-4))
        proc = self.ok(run(["run", path, "--out", work_path("out_quiet"), "-q", "--set", "output.plot=false"]))
        self.assertNotIn("info", proc.stderr, describe(proc))
        proc = self.ok(run(["check", path, "--quiet"]))

    def test_settling_progress_estimates_the_time_to_settling(self):
        # 2 ms: the particles are still falling (the estimate may say "unknown"); the line is what counts.
        path = write(work_path("settle.toml"), tiny_scenario(end=2e-3).replace(
            "[settle]\nenabled = false", "[settle]\nenabled = true\ncheck_interval = 2e-5\nhold_time = 1e-4"))
        proc = self.ok(run(["run", path, "--out", work_path("out_settle"), "--set", "output.plot=false",
                            "--set", "output.vtu=false"], env_extra={"SLMSIM_PROGRESS_INTERVAL": "0"}))
        self.assertIn("ETA to time.end", proc.stderr, describe(proc))
        self.assertIn("settling ETA", proc.stderr, describe(proc))


KIND_FILES = {"powder_bed": "powder_bed_soft.toml", "absorptivity": "absorptivity.toml",
              "laser_dem": "laser_dem_track.toml", "otm_thermal": "otm_table1.toml",
              "otm_fusion": "otm_fusion.toml", "otm_droplet": "otm_droplet.toml",
              "plate_track": "plate_track.toml", "track": "track.toml", "spreading": "spreading.toml"}
# Keys a reader reads only in a mode: the settings that make it read them.
NEEDS = {("laser_dem", "contact.damping"): ["--set", "mode=thermo_mechanical"],
         ("laser_dem", "contact.tangential_velocity"): ["--set", "mode=thermo_mechanical"],
         **{("laser_dem", f"contact.{k}"): ["--set", "mode=thermo_mechanical"]
            for k in ("preset", "tangential", "rolling", "cohesion")}}


def list_models():
    """(key, keyword, kinds) per row of `slmsim list-models`."""
    proc = run(["list-models"])
    assert proc.returncode == 0, describe(proc)
    rows = []
    for line in proc.stdout.splitlines()[2:]:
        parts = line.split()
        if len(parts) >= 4:
            rows.append((parts[1], parts[2], parts[3]))
    return rows


class ListModels(Base):
    def test_every_kind_and_keyword_the_readers_accept(self):
        rows = list_models()
        kinds = {kw for key, kw, _ in rows if key == "kind"}
        self.assertEqual(kinds, set(KIND_FILES))
        groups = {}
        for key, kw, row_kinds in rows:
            if key in ("kind", "(always)"):
                continue
            for kind in (KIND_FILES if row_kinds == "(all)" else row_kinds.split(",")):
                groups.setdefault((kind, key), []).append(kw)
        self.assertIn(("otm_fusion", "newton.linear_solver"), groups)
        self.assertIn(("otm_droplet", "drop.shape"), groups)
        accepted_once = set()
        for (kind, key), keywords in sorted(groups.items()):
            with self.subTest(kind=kind, key=key):
                scen = os.path.join(cliutil.SOURCE, "scenarios", KIND_FILES[kind])
                extra = NEEDS.get((kind, key), [])
                if kind == "otm_fusion":
                    extra = extra + ["--unset", "sweep"]
                proc = run(["check", scen, "--set", f"{key}=zzzzzz"] + extra)
                self.assert_bad(proc, f"'{key}'", "accepted: ")
                accepted = proc.stderr.split("accepted: ")[-1].strip().split(", ")
                self.assertEqual(accepted, keywords, describe(proc))
                # Each listed keyword is accepted by the reader (it may still need other keys); a key
                # that several kinds share has one reader, so each keyword is tried in one kind.
                for kw in keywords:
                    if (key, kw) in accepted_once:
                        continue
                    accepted_once.add((key, kw))
                    proc = run(["check", scen, "--set", f"{key}={kw}"] + extra)
                    self.assertNotIn("is not accepted", proc.stderr, describe(proc))


if __name__ == "__main__":
    cliutil.main()
