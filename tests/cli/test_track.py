#!/usr/bin/env python3
"""A single track over a powder layer (kind = "track", issue 19; docs/track.md), at tiny size.

- scenarios/track.toml coarsened (2.5 points per D50, 3 steps of 2 us at 150 W): the run finishes;
  the thermal ledger closes to 1e-9 of the absorbed energy and the laser ledger to 1e-12 of the
  emitted; the mass ledger closes exactly (points in the body + vaporised + ejected = initial) and the
  nodal masses sum to the points' to 1e-12; the cropping is right (the kept, removed-above-the-layer
  and outside-the-box counts recomputed here from the particle file); the VTU series opens with
  meshio and its particle_id field holds exactly the kept particles' ids and −1 (the plate), every
  particle with as many points as it has in track_points.csv; the series has the melt-pool columns;
  cross_sections.csv and summary.json carry the track measures.
- without the powder file (the bare plate) the run finishes with no particle points.
- the stationary spot (bare plate, evaporation on, 300 W, 4 us) evaporates mass, and the mass ledger
  closes to 1e-12 with it.
- bad input: a layer that keeps no particle, an unknown [powder] key, rays.surface = "indicator":
  exit 2, key named.
"""
import csv
import json
import os
import sys
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import cliutil  # noqa: E402
from cliutil import run, describe, work_path  # noqa: E402

TINY = ["--set", "discretisation.resolution=2.5", "--set", "time.end=6e-6", "--set", "output.interval=2e-6",
        "--set", "output.plot=false", "--set", "rays.per_set=200", "--set", "dirichlet.below_z=-23.9e-6"]


def scenario():
    return os.path.join(cliutil.SOURCE, "scenarios", "track.toml")


def summary(path):
    with open(os.path.join(path, "summary.json")) as f:
        return json.load(f)


def read_rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def expected_layer(path, length, width, thickness=40e-6, half_width=40e-6):
    """The cut of scenarios/track/layer.hpp recomputed from the file: kept ids, above, outside."""
    rows = [r for r in read_rows(path) if r["wall"] == "0"]
    x = [float(r["x"]) for r in rows]
    y = [float(r["y"]) for r in rows]
    z = [float(r["z"]) for r in rows]
    rad = [float(r["radius"]) for r in rows]
    cx = 0.5 * (min(a - b for a, b in zip(x, rad)) + max(a + b for a, b in zip(x, rad)))
    cy = 0.5 * (min(a - b for a, b in zip(y, rad)) + max(a + b for a, b in zip(y, rad)))
    z0 = min(a - b for a, b in zip(z, rad))
    kept, above, outside = [], 0, 0
    for r, xi, yi, zi, ri in zip(rows, x, y, z, rad):
        xi, yi, zi = xi - cx, yi - cy, zi - z0
        if zi + ri > thickness:
            above += 1
        elif abs(yi) > half_width or abs(yi) + ri > width / 2 or abs(xi) + ri > length / 2:
            outside += 1
        else:
            kept.append(int(r["id"]))
    return kept, above, outside


class Track(unittest.TestCase):
    def test_tiny_track_closes_its_ledgers_and_carries_the_particle_ids(self):
        out = work_path("track_tiny")
        proc = run(["-q", "run", scenario(), "--out", out, "--threads", "2"] + TINY, timeout=600)
        self.assertEqual(proc.returncode, 0, describe(proc))
        s = summary(out)
        e, r, m, lay, d = s["energy"], s["result"], s["mass"], s["layer"], s["discretisation"]
        self.assertFalse(r["failed"])
        self.assertEqual(r["steps"], 3)
        self.assertGreater(e["absorbed"], 0.0)
        self.assertLess(abs(e["balance_error_relative"]), 1e-9)
        self.assertLess(abs(e["laser_balance_error"]), 1e-12 * e["emitted"])
        self.assertEqual(m["balance_error_relative"], 0.0)
        self.assertLess(abs(m["nodal_error_relative"]), 1e-12)
        # Cropping.
        kept, above, outside = expected_layer(os.path.join(cliutil.SOURCE, "scenarios", "data",
                                                           "track_316l_layer.csv"),
                                                 d["plate_length"], d["plate_width"])
        self.assertEqual(lay["particles"], len(kept))
        self.assertEqual(lay["removed_above_layer"], above)
        self.assertEqual(lay["left_out_outside_box"], outside)
        self.assertGreater(above, 0)
        self.assertGreater(outside, 0)
        self.assertAlmostEqual(d["spacing"], lay["d50"] / 2.5, delta=1e-15)
        self.assertEqual(d["plate_points"] + d["particle_points"], d["material_points"])
        # Particle ids in the VTU frames and the final points.
        import meshio
        vtus = sorted(f for f in os.listdir(out) if f.endswith(".vtu"))
        self.assertEqual(len(vtus), 4)
        mesh = meshio.read(os.path.join(out, vtus[-1]))
        ids = mesh.point_data["particle_id"].reshape(-1).astype(int)
        self.assertEqual(set(ids.tolist()), set(kept) | {-1})
        for field in ["temperature", "liquid_fraction", "velocity", "melted"]:
            self.assertIn(field, mesh.point_data)
        self.assertEqual(mesh.point_data["velocity"].shape[1], 3)
        pts = read_rows(os.path.join(out, "track_points.csv"))
        self.assertEqual(len(pts), len(ids))
        self.assertEqual(sorted(int(float(p["particle_id"])) for p in pts), sorted(ids.tolist()))
        # Series and sections.
        rows = read_rows(os.path.join(out, "series.csv"))
        for col in ["beam_x", "pool_length", "pool_width", "pool_depth", "pool_height"]:
            self.assertIn(col, rows[0])
        self.assertAlmostEqual(float(rows[-1]["beam_x"]), -75e-6 + 1.0 * 6e-6, delta=1e-12)
        secs = read_rows(os.path.join(out, "cross_sections.csv"))
        self.assertEqual(len({row["section_x"] for row in secs}), s["result"]["track"]["sections"])
        self.assertEqual(r["particles"]["total"], len(kept))
        self.assertEqual(r["particles"]["fully_fused"] + r["particles"]["partly_fused"]
                         + r["particles"]["not_fused"], len(kept))
        # Continuity along x: beads.csv lists the summary's beads and gaps.
        t = r["track"]
        self.assertIn(t["continuity"], ("continuous", "beads", "none"))
        rows_b = read_rows(os.path.join(out, "beads.csv"))
        self.assertEqual(sum(1 for b in rows_b if b["kind"] == "bead"), t["beads"])
        self.assertEqual(sum(1 for b in rows_b if b["kind"] == "gap"), t["gaps"])
        self.assertIn("contact_angle_deg", secs[0])

    def test_bare_plate_runs(self):
        out = work_path("track_bare")
        proc = run(["-q", "run", scenario(), "--out", out, "--unset", "powder.file",
                    "--set", "discretisation.spacing=12e-6"] + TINY[2:], timeout=600)
        self.assertEqual(proc.returncode, 0, describe(proc))
        s = summary(out)
        self.assertEqual(s["layer"]["particles"], 0)
        self.assertEqual(s["discretisation"]["particle_points"], 0)
        self.assertLess(abs(s["energy"]["balance_error_relative"]), 1e-9)

    def test_evaporated_mass_is_in_the_mass_ledger(self):
        # The stationary spot (bare plate, evaporation and recoil on) at 300 W for 4 us: the surface
        # evaporates; the mass ledger books it (in the body + evaporated + vaporised + ejected = initial).
        spot = os.path.join(cliutil.SOURCE, "scenarios", "stationary_spot.toml")
        out = work_path("spot_mass")
        proc = run(["-q", "run", spot, "--out", out, "--threads", "2", "--unset", "sweep", "--set", "beam.power=300.0",
                    "--set", "time.end=4e-6", "--set", "output.interval=2e-6", "--set", "output.plot=false"],
                   timeout=600)
        self.assertEqual(proc.returncode, 0, describe(proc))
        m = summary(out)["mass"]
        self.assertGreater(m["evaporated"], 1e-9 * m["initial"])
        self.assertLess(abs(m["balance_error_relative"]), 1e-12)

    def test_bad_input(self):
        cases = [
            (["--set", "powder.layer_thickness=1e-6"], "powder.file"),
            (["--set", "powder.thickness=1e-5"], "powder.thickness"),
            (["--set", "rays.surface=indicator"], "rays.surface"),
        ]
        for sets, key in cases:
            with self.subTest(key=key):
                proc = run(["check", scenario()] + sets)
                self.assertEqual(proc.returncode, 2, describe(proc))
                self.assertIn(key, proc.stderr)


if __name__ == "__main__":
    cliutil.main()
