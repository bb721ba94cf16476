#!/usr/bin/env python3
"""`slmsim scanpath inspect FILE`: the summary of a good file; malformed rows stop with exit 2 and the line."""
import os
import re
import sys
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import cliutil  # noqa: E402
from cliutil import run, describe, work_path, write  # noqa: E402

GOOD_SI = """# Mode X Y Z Power Param
1 0 0 0 0 0
0 1e-3 0 0 200 0.5
1 1e-3 1e-4 0 0 0
0 0 1e-4 0 200 0.5
"""

GOOD_MM = """units mm
1 0 0 0 0 0
0 1 0 0 0.5 500
"""


def numbers_in(text, label):
    """The numbers on the line that starts with `label` (case-insensitive)."""
    for line in text.splitlines():
        if line.strip().lower().startswith(label):
            return [float(x) for x in re.findall(r"[-+]?\d+(?:\.\d*)?(?:[eE][-+]?\d+)?", line)]
    raise AssertionError(f"no line starting with {label!r} in:\n{text}")


class Inspect(unittest.TestCase):
    def test_good_file(self):
        path = write(work_path("good.txt"), GOOD_SI)
        proc = run(["scanpath", "inspect", path])
        self.assertEqual(proc.returncode, 0, describe(proc))
        out = proc.stdout.lower()
        for word in ["segments", "time", "energy", "longest jump"]:
            self.assertIn(word, out, describe(proc))
        # Two lines of 1 mm at 0.5 m/s: 4 ms at 200 W = 0.8 J; the jump is 0.1 mm.
        self.assertIn(0.8, [round(x, 12) for x in numbers_in(proc.stdout, "energy")], describe(proc))
        self.assertTrue(any(abs(x - 4e-3) < 1e-12 for x in numbers_in(proc.stdout, "total time")), describe(proc))
        self.assertTrue(any(abs(x - 1e-4) < 1e-12 for x in numbers_in(proc.stdout, "longest jump")), describe(proc))

    def test_millimetre_file_needs_nominal_power(self):
        path = write(work_path("good_mm.txt"), GOOD_MM)
        proc = run(["scanpath", "inspect", path, "--nominal-power", "400"])
        self.assertEqual(proc.returncode, 0, describe(proc))
        # 1 mm at 500 mm/s = 2 ms at 0.5 × 400 W = 0.4 J.
        self.assertTrue(any(abs(x - 0.4) < 1e-12 for x in numbers_in(proc.stdout, "energy")), describe(proc))

    def test_malformed_row_names_the_line(self):
        path = write(work_path("bad.txt"), GOOD_SI + "0 2e-3 0 0 200\n")  # five columns on line 6
        proc = run(["scanpath", "inspect", path])
        self.assertEqual(proc.returncode, 2, describe(proc))
        self.assertIn("bad.txt:6:", proc.stderr, describe(proc))
        self.assertNotIn("internal error", proc.stderr)

    def test_non_numeric_value(self):
        path = write(work_path("bad2.txt"), "1 0 0 0 0 0\n0 1e-3 zero 0 200 0.5\n")
        proc = run(["scanpath", "inspect", path])
        self.assertEqual(proc.returncode, 2, describe(proc))
        self.assertIn("bad2.txt:2:", proc.stderr, describe(proc))

    def test_missing_file(self):
        proc = run(["scanpath", "inspect", work_path("no_such_path.txt")])
        self.assertEqual(proc.returncode, 2, describe(proc))
        self.assertIn("no_such_path.txt", proc.stderr, describe(proc))

    def test_no_file_argument(self):
        proc = run(["scanpath", "inspect"])
        self.assertEqual(proc.returncode, 2, describe(proc))


if __name__ == "__main__":
    cliutil.main()
