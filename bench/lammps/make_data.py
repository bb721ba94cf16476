#!/usr/bin/env python3
"""Converts a slmsim particles.csv into a LAMMPS data file (atom_style sphere, SI units)."""
import csv
import sys

src, dst = sys.argv[1], sys.argv[2]
rows = [r for r in csv.DictReader(open(src)) if r["wall"] == "0"]
with open(dst, "w") as f:
    f.write("slmsim bed\n\n%d atoms\n1 atom types\n\n" % len(rows))
    f.write("0 1.0e-3 xlo xhi\n0 1.0e-3 ylo yhi\n0 5.0e-3 zlo zhi\n\nAtoms # sphere\n\n")
    for k, r in enumerate(rows, 1):
        f.write("%d 1 %.17g 7874 %.17g %.17g %.17g\n" % (k, 2 * float(r["radius"]), float(r["x"]), float(r["y"]), float(r["z"])))
