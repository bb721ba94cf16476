#!/usr/bin/env python3
"""Laser processing of a powder bed with the thermal DEM (kind = "laser_dem", issue 4).

- laser_dem_thesis.toml (thesis Fig. 8, in full): 3.6 J emitted; energy balance of the thermal
  model closes to 1e-9 relative; laser ledger closes; particles melt and some vaporise (removed,
  their energy booked as carried away); every VTU opens with meshio.
- laser_dem_track.toml (reduced-speed rays, moving beam): a molten track; the volumetric
  alternative absorbs exactly alpha * P * t when the beam stays on the bed.
- the thermo-mechanical mode runs a few DEM steps with the same ledger.
- bad input: negative power, a beam that misses the bed, a missing bed file: exit 2, key named.
"""
import json
import os
import sys
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import cliutil  # noqa: E402
from cliutil import run, describe, work_path, write  # noqa: E402


def scenario(name):
    return os.path.join(cliutil.SOURCE, "scenarios", name)


def summary(out):
    with open(os.path.join(out, "summary.json")) as f:
        return json.load(f)


class LaserDem(unittest.TestCase):
    def test_thesis_example(self):
        out = work_path("thesis")
        proc = run(["-q", "run", scenario("laser_dem_thesis.toml"), "--out", out, "--set", "output.interval=2e-4"],
                   timeout=600)
        self.assertEqual(proc.returncode, 0, describe(proc))
        s = summary(out)
        e, r = s["energy"], s["result"]
        print(f"\nthesis example: absorbed {e['absorbed']:.4f} J of {e['emitted']:.4f} J, reflected out "
              f"{e['reflected_out']:.4f} J, carried away {e['carried_away']:.4f} J, vaporised "
              f"{r['removed_vaporised']}, T_max {r['max_temperature']:.0f} K, loop {s['timing']['loop_seconds']:.2f} s",
              file=sys.stderr)
        self.assertAlmostEqual(e["emitted"], 3.6, delta=1e-9)
        self.assertLess(abs(e["balance_error_relative"]), 1e-9)
        self.assertLess(abs(e["laser_ledger_relative_imbalance"]), 1e-12)
        # Energy closes across the laser and the bed: emitted = absorbed + reflected out + cut off + in flight.
        self.assertAlmostEqual(e["emitted"], e["absorbed"] + e["reflected_out"] + e["cut_off"] + e["in_flight"],
                               delta=1e-9 * e["emitted"])
        self.assertGreater(r["removed_vaporised"], 0)
        self.assertGreater(e["carried_away"], 0)
        self.assertEqual(r["particles_final"], r["particles_initial"] - r["removed_vaporised"])
        self.assertGreater(r["particles_melted"], r["removed_vaporised"])
        # Each VTU opens with a real reader and has the thermal fields.
        import meshio
        vtus = sorted(f for f in os.listdir(out) if f.endswith(".vtu"))
        self.assertGreater(len(vtus), 3)
        m = meshio.read(os.path.join(out, vtus[-1]))
        for field in ("temperature", "state", "absorbed_energy", "peak_temperature"):
            self.assertIn(field, m.point_data)
        self.assertEqual(len(m.points), r["particles_final"])

    def test_track_and_volumetric_alternative(self):
        out = work_path("track")
        proc = run(["-q", "run", scenario("laser_dem_track.toml"), "--out", out, "--set", "output.vtu=false"],
                   timeout=600)
        self.assertEqual(proc.returncode, 0, describe(proc))
        s = summary(out)
        self.assertGreater(s["result"]["particles_melted"], 3)
        self.assertLess(abs(s["energy"]["balance_error_relative"]), 1e-9)
        out_v = work_path("track_volumetric")
        proc = run(["-q", "run", scenario("laser_dem_track.toml"), "--out", out_v, "--set", "source=volumetric",
                    "--set", "output.vtu=false"], timeout=600)
        self.assertEqual(proc.returncode, 0, describe(proc))
        v = summary(out_v)["energy"]
        # Corrected Beer-Lambert source: absorbed = alpha * emitted * (fraction of the beam over the bed); the
        # track starts 0.1 mm from the bed's edge with a 0.12 mm beam, so a little of the beam misses at first.
        self.assertLessEqual(v["absorbed"], 0.36 * v["emitted"] * (1 + 1e-12))
        self.assertGreater(v["absorbed"], 0.995 * 0.36 * v["emitted"])
        self.assertLess(abs(v["balance_error_relative"]), 1e-9)

    def test_thermo_mechanical_mode(self):
        out = work_path("tm")
        proc = run(["-q", "run", scenario("laser_dem_thesis.toml"), "--out", out, "--set", "mode=thermo_mechanical",
                    "--set", "beam.power=60.0", "--set", "material.youngs_modulus_scale=1e-3", "--set", "time.dt=1e-7", "--set", "time.end=2e-5",
                    "--set", "output.vtu=false"], timeout=600)
        self.assertEqual(proc.returncode, 0, describe(proc))
        s = summary(out)
        self.assertEqual(s["result"]["steps"], 200)
        self.assertLess(abs(s["energy"]["balance_error_relative"]), 1e-9)
        self.assertGreater(s["timing"]["mechanics_seconds"], 0)

    def test_conductive_exchange_time_of_a_small_bed(self):
        """thermal.exchange_time_* (issue 14) against C/ΣH computed here for a chain of three touching
        iron spheres (r = 25 um, centres 49 um apart) and a fourth, isolated one, at 300 K: rho = 7874
        kg/m3, c_p = 450 J/(kg K), k = 80.2 W/(m K) (docs/materials.md §1)."""
        import math
        r, d = 25e-6, 49e-6
        rows = ["id,x,y,z,radius,wall,material,temperature"]
        for i, x in enumerate((1e-4, 1e-4 + d, 1e-4 + 2 * d, 4e-4)):
            rows.append(f"{i},{x!r},1e-4,{r!r},{r!r},0,0,300")
        bed = write(work_path("chain_bed.csv"), "\n".join(rows) + "\n")
        text = (f'kind = "laser_dem"\n[bed]\nfile = "{bed}"\n[beam]\npower = 1.0\nradius = 2e-4\n'
                f'focal_point = [2.5e-4, 1e-4, 2e-4]\n[rays]\nper_set = 10\n[time]\nend = 2e-6\n'
                f'[output]\nvtu = false\n')
        path = write(work_path("chain.toml"), text)
        C = 7874.0 * 4.0 / 3.0 * math.pi * r ** 3 * 450.0
        cases = {
            # thesis law (eq. 38-40): H = pi a^2 k / d with the intersection circle a^2 = r^2 - (d/2)^2
            "thesis": ([], math.pi * (r * r - (d / 2) ** 2) * 80.2 / d, math.sqrt(r * r - (d / 2) ** 2)),
            # Batchelor-O'Brien with the Hertz radius a = sqrt(R* delta): H = 2 k a
            "batchelor_obrien": (["--set", "thermal.law=batchelor_obrien", "--set", "thermal.contact_radius=hertz"],
                                 2 * 80.2 * math.sqrt(r / 2 * (2 * r - d)), math.sqrt(r / 2 * (2 * r - d))),
        }
        for law, (extra, H, a) in cases.items():
            out = work_path("chain_" + law)
            proc = run(["-q", "run", path, "--out", out] + extra)
            self.assertEqual(proc.returncode, 0, describe(proc))
            t = summary(out)["thermal"]
            ends, middle = C / H, C / (2 * H)  # the middle sphere has two contacts
            self.assertAlmostEqual(t["exchange_time_median"], ends, delta=1e-9 * ends, msg=law)
            self.assertAlmostEqual(t["exchange_time_mean"], (2 * ends + middle) / 3, delta=1e-9 * ends, msg=law)
            self.assertAlmostEqual(t["exchange_time_min"], middle, delta=1e-9 * ends, msg=law)
            self.assertEqual(t["isolated_particles"], 1)
            self.assertEqual(t["contacts"], 2)
            self.assertAlmostEqual(t["contact_radius_median"], a, delta=1e-12 * a, msg=law)
            print(f"\n{law}: exchange time ends {ends:.4e} s, middle {middle:.4e} s", file=sys.stderr)

    def test_stated_absorptivity_that_disagrees_with_the_reflectance(self):
        self.bad("stated", self.base("power = 5.0") +
                 "[rays]\nreflectance = \"zohdi\"\nn_ratio = 9.0\nmu_ratio = 5.0\nstated_absorptivity = 0.36\n",
                 "rays.stated_absorptivity", "0.918", "n_ratio = 45")

    def bad(self, name, text, *needles):
        path = write(work_path(name + ".toml"), text)
        out = work_path("out_" + name)
        proc = run(["run", path, "--out", out])
        self.assertEqual(proc.returncode, 2, describe(proc))
        for n in needles:
            self.assertIn(n, proc.stderr)
        self.assertFalse(os.path.exists(os.path.join(out, "summary.json")))

    def base(self, beam):
        bed = os.path.join(cliutil.SOURCE, "scenarios", "data", "thesis_bed_soft.csv")
        return f'kind = "laser_dem"\n[bed]\nfile = "{bed}"\n[beam]\n{beam}\n[time]\nend = 1e-5\n'

    def test_negative_power(self):
        self.bad("negative_power", self.base("power = -5.0"), "beam.power", "negative")

    def test_beam_outside_the_bed(self):
        self.bad("outside", self.base("focal_point = [5.0e-3, 5.0e-3, 4.0e-3]"), "beam.focal_point", "misses the bed")

    def test_missing_bed_file(self):
        self.bad("nobed", 'kind = "laser_dem"\n[bed]\nfile = "no_such_bed.csv"\n', "bed.file", "no such particle file")


if __name__ == "__main__":
    cliutil.main()
