#!/bin/sh
# Runs Debian's LAMMPS (pair_style gran/hertz/history, MPI) and slmsim on the same settled
# thesis bed (1608 iron spheres, r = 60-70 um, 1 x 1 mm container, dt = 1e-8 s) for the same
# number of steps with the same core count, and prints particle-steps per second and the ratio.
#
#   bench/lammps/compare.sh [STEPS] [BUILD_DIR]     (default 20000 steps, build/release)
#
# Needs: apt-get install lammps (Debian 12: LAMMPS 20220106). Both codes use the Hertz law with
# E* = E/(2(1-nu^2)), the same density, gravity and time step; the bed is the E/1000-settled bed
# of scenarios/data/thesis_bed_soft.csv, so both run it with E/1000 to stay at rest with ~3500
# contacts (the cost per contact does not depend on E).
set -eu
STEPS=${1:-20000}
BUILD=${2:-build/release}
HERE=$(cd "$(dirname "$0")" && pwd)
ROOT=$(cd "$HERE/../.." && pwd)
WORK=$(mktemp -d /tmp/slmsim_lammps.XXXXXX)
trap 'rm -rf "$WORK"' EXIT
command -v lmp >/dev/null || { echo "lammps not installed: apt-get install lammps" >&2; exit 2; }
BED="$ROOT/scenarios/data/thesis_bed_soft.csv"
/usr/bin/python3 "$HERE/make_data.py" "$BED" "$WORK/bed.data"
# E* = E/(2(1-nu^2)) with E = 211 GPa/1000, nu = 0.29;  LAMMPS hertz: F = sqrt(delta R*) (kn delta - meff gamman v_n)
# with kn = 4/3 E* (units of pressure).
KN=$(/usr/bin/python3 -c "E=211e9*1e-3; nu=0.29; print(4/3*E/(2*(1-nu*nu)))")
KT=$(/usr/bin/python3 -c "print($KN*2/7)")
sed -e "s/@KN@/$KN/g" -e "s/@KT@/$KT/g" -e "s/@STEPS@/$STEPS/g" "$HERE/in.bed" > "$WORK/in.bed"
cat > "$WORK/slmsim.toml" <<TOML
kind = "powder_bed"
title = "LAMMPS comparison"
[material]
preset = "iron"
youngs_modulus_scale = 1e-3
[powder]
source = "file"
file = "$BED"
[container]
size = [1.0e-3, 1.0e-3, 5.0e-3]
[contact]
friction = 0.3
[time]
dt = 1e-8
end = $(/usr/bin/python3 -c "print($STEPS*1e-8)")
[settle]
enabled = false
[output]
interval = 0
vtu = false
plot = false
progress = false
TOML
N=$(($(wc -l < "$BED") - 1))
for np in 1 2; do
  cd "$WORK"
  t0=$(date +%s.%N)
  OMP_NUM_THREADS=1 mpirun --allow-run-as-root --oversubscribe -np $np lmp -in in.bed -log log.$np -screen none
  t1=$(date +%s.%N)
  lmp_loop=$(awk '/^Loop time of/ {print $4}' log.$np)
  contacts=$(awk '/^Neighbor list builds/ {print}' log.$np | head -1)
  lmp_rate=$(/usr/bin/python3 -c "print($STEPS*$N/$lmp_loop)")
  "$ROOT/$BUILD/slmsim" -q run slmsim.toml --out "$WORK/out$np" --threads $np
  sl_rate=$(/usr/bin/python3 -c "import json;print(json.load(open('$WORK/out$np/summary.json'))['timing']['particle_steps_per_second'])")
  sl_contacts=$(/usr/bin/python3 -c "import json;print(json.load(open('$WORK/out$np/summary.json'))['result']['contacts'])")
  /usr/bin/python3 - <<PY
lmp=$lmp_rate; sl=$sl_rate
print(f"cores {$np}: LAMMPS {lmp:.3e} particle-steps/s, slmsim {sl:.3e} particle-steps/s ({$sl_contacts} contacts), ratio slmsim/LAMMPS = {sl/lmp:.2f}")
PY
  cd "$ROOT"
done
