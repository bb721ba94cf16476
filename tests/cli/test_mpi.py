#!/usr/bin/env python3
"""`mpirun -np N slmsim run FILE` for the OTM kinds (issue 17; docs/otm_solvers.md, "MPI").

- plate_track (plate_track_verification.toml at 10 um, 1e-4 s), the default matrix-free thermal
  path: 2 ranks give byte-identical series.csv, melt_pool.csv and VTU frames as 1 rank (the rows a
  rank computes are summed in the same point order as on one rank, and gathered without arithmetic),
  and 2 ranks run twice are byte-identical; only rank 0 writes (the same file list as 1 rank).
- plate_track with linear_solver.backend = "petsc" (CG + GAMG on PETSC_COMM_WORLD): 2 ranks agree
  with 1 rank to the solver tolerance (max temperature to 1e-6 K, pool to 1e-3 of its size), and 2
  ranks twice are byte-identical.
- otm_fusion (4 W, 2 steps) with PETSc (GMRES + ILU(0) on 1 rank, GMRES + block Jacobi/ILU(0) on 2):
  the end state agrees to the solver tolerance (max temperature to 1e-6 K), the ledger closes to
  1e-10 on both, 2 ranks twice are byte-identical.
- a checkpoint of a 2-rank run resumes on 2 ranks to the uninterrupted result, and is refused on 1
  rank (exit 2, naming mpirun -np 2); a DEM kind under 2 ranks is refused (exit 2, the kind named).
Skipped (exit 77, with the reason) where mpirun is missing or slmsim was built without MPI.
"""
import json
import os
import shutil
import subprocess
import sys
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import cliutil  # noqa: E402
from cliutil import run, describe, work_path  # noqa: E402

SKIP = 77  # CTest's SKIP_RETURN_CODE for this file (tests/CMakeLists.txt)
MPIRUN = shutil.which("mpirun")
PLATE = ["--set", "plate.spacing=10e-6", "--set", "time.end=1e-4", "--set", "output.interval=5e-5",
         "--set", "output.plot=false"]
FUSION = ["--set", "time.end=1e-5", "--set", "output.interval=5e-6", "--set", "output.plot=false",
          "--set", "sweep.values=[4.0]", "--set", "linear_solver.backend=petsc"]


def scenario(name):
    return os.path.join(cliutil.SOURCE, "scenarios", name)


def mpi(ranks, args, timeout=300):
    """slmsim under mpirun (as root in containers OpenMPI needs the two flags)."""
    env = dict(os.environ)
    env.setdefault("OMP_NUM_THREADS", "1")
    env.setdefault("SLMSIM_RENDER", "off")
    cmd = [MPIRUN, "--allow-run-as-root", "--oversubscribe", "-np", str(ranks), cliutil.SLMSIM] + \
        [str(a) for a in args]
    return subprocess.run(cmd, cwd=cliutil.WORK, env=env, capture_output=True, text=True, timeout=timeout)


def summary(out):
    with open(os.path.join(out, "summary.json")) as f:
        return json.load(f)


def read(path):
    with open(path, "rb") as f:
        return f.read()


def files(out):
    return sorted(p for p in os.listdir(out) if p != "summary.json")


def run_ok(test, ranks, args):
    proc = mpi(ranks, args) if ranks > 1 else run(args, timeout=300)
    test.assertEqual(proc.returncode, 0, describe(proc))
    return proc


class MpiRuns(unittest.TestCase):
    plates = None  # the matrix-free plate_track runs (1 rank, 2 ranks, 2 ranks again), made once

    def run_ok(self, ranks, args):
        return run_ok(self, ranks, args)

    def plate_runs(self):
        if MpiRuns.plates is None:
            outs = [work_path(f"plate_{n}") for n in ("1", "2a", "2b")]
            for ranks, out in zip((1, 2, 2), outs):
                self.run_ok(ranks, ["-q", "run", scenario("plate_track_verification.toml"), "--out", out] +
                            PLATE)
            MpiRuns.plates = outs
        return MpiRuns.plates

    def assert_same_files(self, a, b, names):
        for name in names:
            with self.subTest(file=name):
                self.assertEqual(read(os.path.join(a, name)), read(os.path.join(b, name)), name)

    def test_plate_track_matrix_free_is_bit_identical_on_1_and_2_ranks(self):
        outs = self.plate_runs()
        s1, s2 = summary(outs[0]), summary(outs[1])
        self.assertEqual(s2["run"]["mpi_ranks"], 2)
        self.assertNotIn("mpi_ranks", s1["run"])
        self.assertGreater(s1["result"]["melt_pool"]["depth"], 0.0)
        self.assertEqual(s1["result"], s2["result"])
        self.assertEqual(s1["energy"], s2["energy"])
        self.assertEqual(files(outs[0]), files(outs[1]))  # rank 1 wrote nothing of its own
        names = [p for p in files(outs[0]) if p.endswith((".csv", ".vtu", ".pvd"))]
        self.assertGreater(len(names), 5)
        self.assert_same_files(outs[0], outs[1], names)
        self.assert_same_files(outs[1], outs[2], names)

    def test_plate_track_petsc_agrees_to_the_tolerance_and_repeats_on_2_ranks(self):
        extra = ["--set", "linear_solver.backend=petsc", "--set", "time.end=5e-5"]
        outs = [work_path(f"plate_petsc_{n}") for n in ("1", "2a", "2b")]
        for ranks, out in zip((1, 2, 2), outs):
            self.run_ok(ranks, ["-q", "run", scenario("plate_track_verification.toml"), "--out", out] +
                        PLATE + extra)
        s1, s2 = summary(outs[0]), summary(outs[1])
        self.assertLess(s2["linear_solver"]["max_relative_residual"], 1e-9)
        self.assertAlmostEqual(s2["result"]["max_temperature"], s1["result"]["max_temperature"], delta=1e-6)
        for key in ("length", "width", "depth"):
            a, b = s1["result"]["melt_pool"][key], s2["result"]["melt_pool"][key]
            self.assertAlmostEqual(a, b, delta=1e-3 * max(a, 1e-9), msg=key)
        self.assertLess(abs(s2["energy"]["balance_error_relative"]), 1e-9)
        self.assertEqual(summary(outs[1])["result"], summary(outs[2])["result"])
        self.assert_same_files(outs[1], outs[2], [p for p in files(outs[1]) if p.endswith((".csv", ".vtu"))])

    def test_thermo_mechanical_fusion_agrees_to_the_tolerance_and_repeats_on_2_ranks(self):
        outs = [work_path(f"fusion_{n}") for n in ("1", "2a", "2b")]
        for ranks, out in zip((1, 2, 2), outs):
            self.run_ok(ranks, ["-q", "run", scenario("otm_fusion.toml"), "--out", out] + FUSION)
        runs = [summary(os.path.join(o, "run_000")) if os.path.isdir(os.path.join(o, "run_000"))
                else summary(o) for o in outs]
        s1, s2, s3 = runs
        self.assertIn("bjacobi", s2["linear_solver"]["solver"])
        self.assertAlmostEqual(s2["result"]["max_temperature"], s1["result"]["max_temperature"], delta=1e-6)
        for s in (s1, s2):
            self.assertLess(abs(s["energy"]["balance_error_relative"]), 1e-10)
        self.assertEqual(s2["result"], s3["result"])
        self.assertEqual(s2["energy"], s3["energy"])

    def test_checkpoint_resumes_on_its_rank_count_only(self):
        full, part = self.plate_runs()[1], work_path("ck_part")
        proc = mpi(2, ["-q", "run", scenario("plate_track_verification.toml"), "--out", part,
                       "--stop-at-step", "7"] + PLATE)
        self.assertEqual(proc.returncode, 0, describe(proc))
        refused = run(["-q", "resume", part], timeout=300)
        self.assertEqual(refused.returncode, 2, describe(refused))
        self.assertIn("2 MPI ranks", refused.stderr)
        self.assertIn("mpirun -np 2", refused.stderr)
        self.run_ok(2, ["-q", "resume", part])
        self.assertEqual(summary(full)["result"], summary(part)["result"])
        self.assert_same_files(full, part, ["series.csv", "melt_pool.csv"])

    def test_dem_kind_is_refused_on_2_ranks(self):
        bed = cliutil.write(work_path("bed.toml"), cliutil.tiny_scenario())
        proc = mpi(2, ["-q", "run", bed, "--out", work_path("bed_out")])
        self.assertEqual(proc.returncode, 2, describe(proc))
        self.assertIn("powder_bed", proc.stderr)
        self.assertIn("MPI ranks", proc.stderr)
        self.assertEqual(proc.stderr.count("slmsim: error"), 1, proc.stderr)  # rank 0 speaks


def preflight():
    """The reason to skip, or None: no mpirun, or an slmsim without MPI."""
    if MPIRUN is None:
        return "mpirun not found (Debian: apt-get install openmpi-bin; `make deps` installs it)"
    probe = mpi(2, ["list-keys", "plate_track"], timeout=120)
    if probe.returncode != 0:
        return f"mpirun -np 2 slmsim does not start: {probe.stderr.strip()[-500:]}"
    return None


if __name__ == "__main__":
    ap_args = sys.argv[1:]
    # cliutil.main() parses the options; the preflight needs them first.
    import argparse
    ap = argparse.ArgumentParser()
    ap.add_argument("--slmsim")
    ap.add_argument("--source")
    ap.add_argument("--work")
    known, _ = ap.parse_known_args(ap_args)
    cliutil.SLMSIM, cliutil.WORK = os.path.abspath(known.slmsim), os.path.abspath(known.work)
    os.makedirs(cliutil.WORK, exist_ok=True)
    reason = preflight()
    if reason:
        print(f"SKIPPED: {reason}")
        sys.exit(SKIP)
    cliutil.main()
