#!/usr/bin/env python3
"""A tiny powder bed run end to end; every output is opened by a real reader.

summary.json (json), scenario.resolved.toml (tomllib, and `slmsim check` on it is
idempotent), particles.pvd + particles_NNNNNN.vtu (meshio), series.csv (csv),
series.png (PNG signature), particles.csv (read back by a second run with
powder.source = "file"). Also --version, list-models, run --help and --set.
"""
import csv
import json
import os
import re
import subprocess
import sys
import tomllib
import unittest
import xml.etree.ElementTree as ET

import meshio
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import cliutil  # noqa: E402
from cliutil import run, describe, listing, tiny_scenario, work_path, write  # noqa: E402

COUNT = 40
END = 2e-3
DT = 1e-7
INTERVAL = 5e-4
EXPECTED_FRAMES = 5  # t = 0, 0.5, 1, 1.5, 2 ms
POINT_FIELDS = {"id": 1, "radius": 1, "velocity": 3, "angular_velocity": 3, "temperature": 1, "state": 1,
                "material": 1, "wall": 1}
SERIES_COLUMNS = ["time", "kinetic_energy", "max_speed", "contacts", "max_overlap_ratio"]
RESOLVED_HEADER = re.compile(r"^# resolved scenario \(all defaults filled in\), from (.*)$")


def strip_header(text):
    """The resolved text without its first line ('# resolved scenario ... from FILE')."""
    first, _, rest = text.partition("\n")
    assert RESOLVED_HEADER.match(first), f"unexpected first line of a resolved scenario: {first!r}"
    return rest


def read_pvd(path):
    root = ET.parse(path).getroot()
    return [(float(d.get("timestep")), d.get("file")) for d in root.iter("DataSet")]


def read_particles_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


class TinyBed(unittest.TestCase):
    """One run of the tiny bed shared by the tests of this class."""

    @classmethod
    def setUpClass(cls):
        cls.scenario = write(work_path("tiny.toml"), tiny_scenario(count=COUNT, end=END))
        cls.out = work_path("out_tiny")
        cls.proc = run(["run", "tiny.toml", "--out", cls.out, "--threads", "2"])
        cls.summary = None
        if cls.proc.returncode == 0:
            with open(os.path.join(cls.out, "summary.json")) as f:
                cls.summary = json.load(f)

    def setUp(self):
        self.assertEqual(self.proc.returncode, 0, "the tiny bed did not run" + describe(self.proc))

    def path(self, name):
        return os.path.join(self.out, name)

    def test_expected_files(self):
        files = set(listing(self.out))
        for f in ["scenario.resolved.toml", "summary.json", "series.csv", "series.png", "particles.pvd",
                  "particles.csv"]:
            self.assertIn(f, files)
        self.assertEqual(sorted(f for f in files if f.endswith(".vtu")),
                         [f"particles_{i:06d}.vtu" for i in range(EXPECTED_FRAMES)])
        leftovers = [f for f in files if f.endswith(".tmp") or f.startswith(".slmsim")]
        self.assertEqual(leftovers, [], "temporary files of the atomic writes were left behind")

    def test_summary(self):
        s = self.summary
        self.assertEqual(s["result"]["free_particles"], COUNT)
        self.assertEqual(s["result"]["wall_particles"], 0)
        self.assertGreater(s["result"]["steps"], 0)
        # settle disabled: the run goes to the end time.
        self.assertEqual(s["result"]["steps"], round(END / DT))
        self.assertAlmostEqual(s["result"]["simulated_time"], END, delta=DT / 2)
        self.assertIs(s["result"]["settled"], False)
        for k in ["loop_seconds", "total_seconds", "particle_steps_per_second"]:
            self.assertIn(k, s["timing"])
            self.assertIsInstance(s["timing"][k], (int, float))
            self.assertGreaterEqual(s["timing"][k], 0)
        self.assertGreaterEqual(s["timing"]["total_seconds"], s["timing"]["loop_seconds"])
        self.assertRegex(s["slmsim"]["version"], r"^\d+\.\d+\.\d+")
        self.assertIn("git_revision", s["slmsim"])
        self.assertEqual(s["scenario"]["kind"], "powder_bed")
        self.assertEqual(s["scenario"]["seed"], 3)
        self.assertEqual(s["run"]["threads"], 2)
        self.assertEqual(s["output"]["frames"], EXPECTED_FRAMES)
        for key, name in s["output"].items():
            if isinstance(name, str):
                self.assertTrue(os.path.isfile(self.path(name)), f"summary output.{key} names missing {name}")

    def test_summary_version_matches_version_flag(self):
        proc = run(["--version"])
        self.assertEqual(proc.returncode, 0, describe(proc))
        self.assertIn(f"slmsim {self.summary['slmsim']['version']} (git {self.summary['slmsim']['git_revision']})",
                      proc.stdout)

    def test_resolved_toml_parses(self):
        with open(self.path("scenario.resolved.toml"), "rb") as f:
            t = tomllib.load(f)
        self.assertEqual(t["kind"], "powder_bed")
        self.assertEqual(t["powder"]["count"], COUNT)
        self.assertEqual(t["time"]["dt"], DT)
        self.assertEqual(t["time"]["end"], END)
        self.assertEqual(t["material"]["youngs_modulus_scale"], 1e-3)
        self.assertEqual(t["container"]["size"], [0.4e-3, 0.4e-3, 1.5e-3])
        self.assertIs(t["settle"]["enabled"], False)
        # defaults are filled in
        self.assertIn("damping", t["contact"])
        self.assertIn("skin", t["neighbour"])
        self.assertIn("gravity", t)

    def test_check_prints_the_resolved_scenario_of_the_run(self):
        proc = run(["check", "tiny.toml"])
        self.assertEqual(proc.returncode, 0, describe(proc))
        with open(self.path("scenario.resolved.toml")) as f:
            self.assertEqual(proc.stdout, f.read())
        self.assertIn("valid powder_bed scenario", proc.stderr)

    def test_check_of_resolved_is_idempotent(self):
        resolved = self.path("scenario.resolved.toml")
        with open(resolved) as f:
            first = f.read()
        proc = run(["check", resolved])
        self.assertEqual(proc.returncode, 0, describe(proc))
        # The first line names the file it came from; everything else must be identical.
        self.assertEqual(RESOLVED_HEADER.match(proc.stdout.partition("\n")[0]).group(1), resolved)
        self.assertEqual(strip_header(proc.stdout), strip_header(first))
        again = write(work_path("resolved_again.toml"), proc.stdout)
        proc2 = run(["check", again])
        self.assertEqual(proc2.returncode, 0, describe(proc2))
        self.assertEqual(strip_header(proc2.stdout), strip_header(first))

    def test_pvd_lists_every_vtu(self):
        frames = read_pvd(self.path("particles.pvd"))
        vtus = sorted(f for f in os.listdir(self.out) if re.fullmatch(r"particles_\d{6}\.vtu", f))
        self.assertEqual(sorted(f for _, f in frames), vtus)
        self.assertEqual(len(frames), EXPECTED_FRAMES)
        times = [t for t, _ in frames]
        self.assertEqual(times, sorted(times))
        self.assertEqual(len(set(times)), len(times))
        for got, want in zip(times, [i * INTERVAL for i in range(EXPECTED_FRAMES)]):
            self.assertAlmostEqual(got, want, delta=DT / 2)

    def test_vtu_open_with_meshio(self):
        for _, name in read_pvd(self.path("particles.pvd")):
            m = meshio.read(self.path(name))
            self.assertEqual(m.points.shape, (COUNT, 3), name)
            for field, comps in POINT_FIELDS.items():
                self.assertIn(field, m.point_data, f"{name}: point_data lacks {field}")
                a = np.asarray(m.point_data[field])
                self.assertEqual(a.shape[0], COUNT, f"{name}: {field}")
                self.assertEqual(a.reshape(COUNT, -1).shape[1], comps, f"{name}: {field} components")
                self.assertTrue(np.all(np.isfinite(a)), f"{name}: {field} has non-finite values")
            ids = np.asarray(m.point_data["id"]).ravel()
            self.assertEqual(len(set(ids.tolist())), COUNT, f"{name}: ids are not unique")
            r = np.asarray(m.point_data["radius"]).ravel()
            self.assertTrue(np.all((r >= 60e-6 * (1 - 1e-9)) & (r <= 70e-6 * (1 + 1e-9))), f"{name}: radius range")
            self.assertTrue(np.all(np.asarray(m.point_data["wall"]).ravel() == 0))
            self.assertTrue(np.allclose(np.asarray(m.point_data["temperature"]).ravel(), 300.0))
            # inside the container
            self.assertTrue(np.all(m.points >= -1e-12) and np.all(m.points <= np.array([0.4e-3, 0.4e-3, 1.5e-3])))

    def test_series_csv(self):
        with open(self.path("series.csv"), newline="") as f:
            rows = list(csv.reader(f))
        header, data = rows[0], rows[1:]
        for c in SERIES_COLUMNS:
            self.assertIn(c, header)
        self.assertEqual(header[0], "time")
        self.assertGreater(len(data), 10)
        values = np.array([[float(v) for v in r] for r in data])
        self.assertEqual(values.shape[1], len(header))
        self.assertTrue(np.all(np.isfinite(values)))
        t = values[:, 0]
        self.assertEqual(t[0], 0.0)
        self.assertTrue(np.all(np.diff(t) > 0), "series.csv time is not strictly increasing")
        self.assertAlmostEqual(t[-1], END, delta=DT / 2)
        self.assertEqual(len(data), round(END / 1e-5) + 1)  # output.series_interval default 1e-5
        self.assertTrue(np.all(values[:, header.index("kinetic_energy")] >= 0))

    def test_series_png(self):
        with open(self.path("series.png"), "rb") as f:
            head = f.read(8)
        self.assertEqual(head, b"\x89PNG\r\n\x1a\n")
        self.assertGreater(os.path.getsize(self.path("series.png")), 1000)

    def test_particles_csv_matches_last_frame(self):
        header, rows = read_particles_csv(self.path("particles.csv"))
        self.assertEqual(header, ["id", "x", "y", "z", "radius", "wall", "material", "temperature"])
        self.assertEqual(len(rows), COUNT)
        last = read_pvd(self.path("particles.pvd"))[-1][1]
        m = meshio.read(self.path(last))
        by_id = {int(i): k for k, i in enumerate(np.asarray(m.point_data["id"]).ravel())}
        for r in rows:
            k = by_id[int(r[0])]
            np.testing.assert_allclose([float(r[1]), float(r[2]), float(r[3])], m.points[k], rtol=1e-10, atol=1e-15)
            # VTU point data is written with 10 significant digits, particles.csv with 17.
            np.testing.assert_allclose(float(r[4]), float(np.asarray(m.point_data["radius"]).ravel()[k]), rtol=1e-9)

    def test_particles_csv_loads_back(self):
        particles = self.path("particles.csv")
        text = tiny_scenario(end=2e-4).replace(
            "count = 40\n", f'source = "file"\nfile = "{particles}"\n')
        write(work_path("from_file.toml"), text)
        out = work_path("out_from_file")
        proc = run(["-q", "run", "from_file.toml", "--out", out])
        self.assertEqual(proc.returncode, 0, describe(proc))
        with open(os.path.join(out, "summary.json")) as f:
            s = json.load(f)
        self.assertEqual(s["result"]["free_particles"], COUNT)
        self.assertEqual(s["result"]["wall_particles"], 0)
        self.assertGreater(s["result"]["steps"], 0)
        # The first frame of the new run is the last state of the old one (positions, ids, radii).
        _, rows = read_particles_csv(particles)
        m = meshio.read(os.path.join(out, "particles_000000.vtu"))
        ids = np.asarray(m.point_data["id"]).ravel()
        by_id = {int(i): k for k, i in enumerate(ids)}
        self.assertEqual(sorted(by_id), sorted(int(r[0]) for r in rows))
        for r in rows:
            k = by_id[int(r[0])]
            np.testing.assert_allclose([float(v) for v in r[1:4]], m.points[k], rtol=1e-10, atol=1e-15)
        with open(os.path.join(out, "scenario.resolved.toml"), "rb") as f:
            t = tomllib.load(f)
        self.assertEqual(t["powder"]["source"], "file")
        self.assertEqual(t["powder"]["file"], particles)


class CommandLineInfo(unittest.TestCase):
    def test_version(self):
        proc = run(["--version"])
        self.assertEqual(proc.returncode, 0, describe(proc))
        m = re.search(r"slmsim (\d+\.\d+\.\d+\S*) \(git ([0-9a-f]{7,40})(-dirty)?\)", proc.stdout)
        self.assertIsNotNone(m, f"--version printed {proc.stdout!r}; expected 'slmsim X.Y.Z (git HASH)'")
        git_dir = os.path.join(cliutil.SOURCE, ".git")
        if os.path.exists(git_dir):
            known = subprocess.run(["git", "-C", cliutil.SOURCE, "cat-file", "-e", m.group(2) + "^{commit}"],
                                   capture_output=True)
            self.assertEqual(known.returncode, 0, f"git revision {m.group(2)} is not a commit of {cliutil.SOURCE}")

    def test_list_models(self):
        proc = run(["list-models"])
        self.assertEqual(proc.returncode, 0, describe(proc))
        for word in ["thesis", "tsuji", "powder_bed", "contact.damping", "iron", "316L", "hertz"]:
            self.assertIn(word, proc.stdout)

    def test_run_help(self):
        proc = run(["run", "--help"])
        self.assertEqual(proc.returncode, 0, describe(proc))
        for word in ["--set", "--out", "--threads"]:
            self.assertIn(word, proc.stdout)

    def test_top_level_help(self):
        proc = run(["--help"])
        self.assertEqual(proc.returncode, 0, describe(proc))
        for word in ["run", "check", "list-models"]:
            self.assertIn(word, proc.stdout)


class Overrides(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        write(work_path("set.toml"), tiny_scenario(end=5e-4))

    def resolved(self, out):
        with open(os.path.join(out, "scenario.resolved.toml"), "rb") as f:
            return tomllib.load(f)

    def test_set_overrides_show_in_resolved(self):
        out = work_path("out_set")
        proc = run(["-q", "run", "set.toml", "--out", out, "--set", "time.dt=5e-8", "--set", "seed=11",
                    "--set", 'title="overridden"', "--set", "contact.friction=0.3", "--set", "output.plot=false"])
        self.assertEqual(proc.returncode, 0, describe(proc))
        t = self.resolved(out)
        self.assertEqual(t["time"]["dt"], 5e-8)
        self.assertEqual(t["seed"], 11)
        self.assertEqual(t["title"], "overridden")
        self.assertEqual(t["contact"]["friction"], 0.3)
        self.assertIs(t["output"]["plot"], False)
        with open(os.path.join(out, "summary.json")) as f:
            s = json.load(f)
        self.assertEqual(s["scenario"]["seed"], 11)
        self.assertEqual(s["result"]["steps"], round(5e-4 / 5e-8))
        self.assertFalse(os.path.exists(os.path.join(out, "series.png")))  # output.plot = false
        # check with the same overrides prints the same resolved scenario
        proc2 = run(["check", "set.toml", "--set", "time.dt=5e-8", "--set", "seed=11", "--set", 'title="overridden"',
                     "--set", "contact.friction=0.3", "--set", "output.plot=false"])
        self.assertEqual(proc2.returncode, 0, describe(proc2))
        with open(os.path.join(out, "scenario.resolved.toml")) as f:
            self.assertEqual(proc2.stdout, f.read())

    def test_set_adds_a_table(self):
        out = work_path("out_set_table")
        proc = run(["-q", "run", "set.toml", "--out", out, "--set", 'contact.damping="tsuji"',
                    "--set", "contact.restitution=0.8"])
        self.assertEqual(proc.returncode, 0, describe(proc))
        t = self.resolved(out)
        self.assertEqual(t["contact"]["damping"], "tsuji")
        self.assertEqual(t["contact"]["restitution"], 0.8)

    def test_set_before_the_file(self):
        # BUG (app/main.cpp:48, `run->add_option("--set", overrides, ...)`): --set is a vector option
        # and CLI11 lets it take several values, so in `slmsim run --set time.end=1e-4 FILE` the
        # scenario FILE is swallowed as a second --set value and the run fails with
        # "--set 'FILE': expected key=value" (exit 2). The help calls --set "repeatable", i.e. one
        # key=value per --set; expected: FILE is the positional scenario (e.g. ->allow_extra_args(false)
        # or ->expected(1) on the option).
        out = work_path("out_set_first")
        proc = run(["-q", "run", "--set", "time.end=2e-4", "set.toml", "--out", out])
        self.assertEqual(proc.returncode, 0, describe(proc))
        self.assertEqual(self.resolved(out)["time"]["end"], 2e-4)


class OutputOptions(unittest.TestCase):
    def test_title_with_an_apostrophe_still_plots(self):
        # BUG (src/slmsim/scenarios/runner.cpp:42-44, plot_series): the plot command is built by
        # pasting the title and paths between single quotes into a std::system() shell line, with
        # no escaping. A title such as "Bob's bed" breaks the quoting ("sh: Syntax error:
        # Unterminated quoted string"), series.png is silently not written (only a warning that
        # wrongly blames matplotlib), and a crafted title runs arbitrary shell commands. Expected:
        # series.png is written for any title (run the script without a shell, or escape).
        write(work_path("quote.toml"), tiny_scenario(end=2e-4, title="Bob's bed"))
        out = work_path("out_quote")
        proc = run(["-q", "run", "quote.toml", "--out", out])
        self.assertEqual(proc.returncode, 0, describe(proc))
        self.assertTrue(os.path.isfile(os.path.join(out, "series.png")),
                        "series.png missing for a title with an apostrophe" + describe(proc))

    def test_title_cannot_inject_shell_commands(self):
        # Same BUG as above: the title reaches /bin/sh unescaped.
        marker = work_path("injected_marker")
        write(work_path("inject.toml"), tiny_scenario(end=2e-4, title=f"x'; touch '{marker}'; echo '"))
        out = work_path("out_inject")
        proc = run(["-q", "run", "inject.toml", "--out", out])
        self.assertEqual(proc.returncode, 0, describe(proc))
        self.assertFalse(os.path.exists(marker), "the scenario title was executed by the shell")

    def test_vtu_off(self):
        # BUG (src/slmsim/scenarios/powder_bed.cpp:119): summary.json always names
        # output.pvd = "particles.pvd", also with output.vtu = false when no PVD/VTU file is
        # written. Expected: every file named under "output" in summary.json exists (or the key is
        # absent when the file is not written).
        write(work_path("novtu.toml"), tiny_scenario(end=2e-4))
        out = work_path("out_novtu")
        proc = run(["-q", "run", "novtu.toml", "--out", out, "--set", "output.vtu=false", "--set", "output.plot=false"])
        self.assertEqual(proc.returncode, 0, describe(proc))
        files = listing(out)
        self.assertEqual([f for f in files if f.endswith(".vtu") or f.endswith(".pvd")], [])
        self.assertIn("summary.json", files)
        self.assertIn("particles.csv", files)
        with open(os.path.join(out, "summary.json")) as f:
            s = json.load(f)
        self.assertEqual(s["output"]["frames"], 0)
        for key, name in s["output"].items():
            if isinstance(name, str):
                self.assertTrue(os.path.isfile(os.path.join(out, name)), f"summary output.{key} names missing {name}")

    def test_interval_zero_gives_first_and_last_frame(self):
        write(work_path("interval0.toml"), tiny_scenario(end=5e-4))
        out = work_path("out_interval0")
        proc = run(["-q", "run", "interval0.toml", "--out", out, "--set", "output.interval=0.0"])
        self.assertEqual(proc.returncode, 0, describe(proc))
        frames = read_pvd(os.path.join(out, "particles.pvd"))
        self.assertEqual([f for _, f in frames], ["particles_000000.vtu", "particles_000001.vtu"])
        self.assertAlmostEqual(frames[0][0], 0.0)
        self.assertAlmostEqual(frames[1][0], 5e-4, delta=DT / 2)

    def test_settle_enabled_runs(self):
        write(work_path("settle.toml"), tiny_scenario(end=5e-4).replace("enabled = false", "enabled = true"))
        out = work_path("out_settle")
        proc = run(["-q", "run", "settle.toml", "--out", out])
        self.assertEqual(proc.returncode, 0, describe(proc))
        with open(os.path.join(out, "summary.json")) as f:
            s = json.load(f)
        self.assertIsInstance(s["result"]["settled"], bool)
        self.assertEqual(s["result"]["free_particles"], COUNT)


if __name__ == "__main__":
    cliutil.main()
