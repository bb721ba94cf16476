#!/bin/sh
# slmsim's metal-powder contact law against LAMMPS's pair_style granular with the same parts, on the
# same bed, in one run: particle-steps per second of each (and their ratio) and a physical figure
# that shows it is the same physics.
#
#   bench/lammps/compare_granular.sh [STEPS] [BUILD_DIR] [CORES] [ROUNDS]
#   (default 5000 steps of 4e-8 s, build/release, 1 core, 2 rounds of LAMMPS then slmsim)
#
# The bed: the settled thesis bed (scenarios/data/thesis_bed_soft.csv, 1608 iron spheres,
# r = 60-70 um, 1 x 1 mm container, E/1000 = 211 MPa, nu = 0.29), released under 1000 g for
# 2e-4 s (5000 steps of 4e-8 s): it compacts,
# the kinetic energy rises and is dissipated by damping, friction and rolling resistance. Figures:
# the drop of the mass centre (um) and the kinetic energy (translational + rotational) at the end and
# at its peak; the two codes integrate differently (Gear 5 vs velocity Verlet) and are chaotic, so
# they agree statistically, not bit for bit.
#
# The parts (slmsim contact.preset = "metal_powder" -> LAMMPS pair_coeff):
#   JKR, w = 2e-4 J/m2          -> jkr E nu gamma, gamma = w/2 (LAMMPS's surface energy)
#   Tsuji damping, e = 0.7      -> damping tsuji with e_L such that alpha(e_L) = sqrt(2) alpha(0.7):
#                                  slmsim's eta_n = sqrt(2) alpha(e) sqrt(m* k_n) (docs/reference.md
#                                  3.3 (b)); Debian's LAMMPS 20220106 has no sqrt(2)
#   Mindlin, kappa = 2(1-nu)/(2-nu), gamma_t = d_n, mu = 0.4 -> tangential mindlin NULL 1.0 0.4 (8 G* a: the same k_t)
#   EPSD rolling mu_r = 0.05    -> rolling sds k_roll gamma_roll 0.05: EPSD's k_r = 2.25 mu_r^2 k_n R*^2
#                                  grows with the contact radius a, SDS's is constant: k_roll = k_r/R*^2
#                                  at the mean contact radius of the compacted bed (a = 3 um, R* = 32.5 um),
#                                  gamma_roll = C_r/R*^2 (the torques act through R*)
# The walls: Hertz without cohesion in both (slmsim contact.wall_work_of_adhesion = 0): Debian's
# LAMMPS 20220106 `fix wall/gran granular jkr` gives NaN positions within 500 steps on this bed (its
# pair_style granular jkr between particles does not).
# Differences kept: LAMMPS limits friction by |F_ne + 2 F_po| (elastic part only), slmsim by
# |F_n + 2 F_po|; LAMMPS's lever is r - delta/2, slmsim's the radical plane; EPSD is not damped once
# fully mobilised.
# Needs: apt-get install lammps (Debian 12: LAMMPS 20220106); only for this bench, not for `make test`.
set -eu
STEPS=${1:-5000}
BUILD=${2:-build/release}
CORES=${3:-1}
ROUNDS=${4:-2}
DT=4e-8
G=9810
HERE=$(cd "$(dirname "$0")" && pwd)
ROOT=$(cd "$HERE/../.." && pwd)
WORK=$(mktemp -d /tmp/slmsim_granular.XXXXXX)
[ -n "${KEEP_WORK:-}" ] || trap 'rm -rf "$WORK"' EXIT   # KEEP_WORK=1 keeps the run folder
command -v lmp >/dev/null || { echo "lammps not installed: apt-get install lammps" >&2; exit 2; }
BED="$ROOT/scenarios/data/thesis_bed_soft.csv"
/usr/bin/python3 "$HERE/make_data.py" "$BED" "$WORK/bed.data"
MODEL=$(/usr/bin/python3 - <<'PY'
import math
E, nu, w, rho = 211e9 * 1e-3, 0.29, 2e-4, 7874.0
alpha = lambda e: 1.2728 - 4.2783*e + 11.087*e**2 - 22.348*e**3 + 27.467*e**4 - 18.022*e**5 + 4.8218*e**6
target = math.sqrt(2) * alpha(0.7)
lo, hi = 0.0, 0.7            # alpha decreases with e: bisection for alpha(e_L) = target
for _ in range(200):
    mid = 0.5 * (lo + hi)
    lo, hi = (mid, hi) if alpha(mid) > target else (lo, mid)
eL = 0.5 * (lo + hi)
estar = E / (2 * (1 - nu * nu))
a, reff, mu_r, f, eta_r = 3e-6, 32.5e-6, 0.05, 2.25, 0.3
m = rho * 4 / 3 * math.pi * 65e-6**3
meff = m / 2
kn = 2 * estar * a
kr = f * mu_r**2 * kn * reff**2                     # EPSD rolling stiffness (N m/rad)
cr = eta_r * 2 * math.sqrt(1.4 * meff * reff**2 * kr)  # its dashpot (N m s/rad)
rest = (f"tangential mindlin NULL 1.0 0.4 rolling sds {kr / reff**2:.10g} {cr / reff**2:.10g} {mu_r} "
        "damping tsuji")
print(f"jkr {E:.10g} {eL:.10g} {nu} {w / 2:.10g} {rest};hertz/material {E:.10g} {eL:.10g} {nu} {rest}")
PY
)
WALL=${MODEL#*;}
MODEL=${MODEL%%;*}
THERMO=$((STEPS / 20))
sed -e "s|@MODEL@|$MODEL|g" -e "s|@WALL@|$WALL|g" -e "s/@G@/$G/g" -e "s/@DT@/$DT/g" -e "s/@STEPS@/$STEPS/g" \
    -e "s/@THERMO@/$THERMO/g" "$HERE/in.granular" > "$WORK/in.granular"
END=$(/usr/bin/python3 -c "print($STEPS*$DT)")
cat > "$WORK/slmsim.toml" <<TOML
kind = "powder_bed"
title = "LAMMPS granular comparison"
gravity = [0.0, 0.0, -$G]
[material]
preset = "iron"
youngs_modulus_scale = 1e-3
[powder]
source = "file"
file = "$BED"
[container]
size = [1.0e-3, 1.0e-3, 5.0e-3]
[contact]
preset = "metal_powder"
wall_work_of_adhesion = 0.0
[time]
dt = $DT
end = $END
[settle]
enabled = false
[output]
interval = 0
series_interval = $(/usr/bin/python3 -c "print($THERMO*$DT)")
vtu = false
plot = false
progress = false
TOML
N=$(($(wc -l < "$BED") - 1))
echo "load before: $(cut -d' ' -f1-3 /proc/loadavg); LAMMPS pair_coeff: $MODEL; walls: $WALL"
cd "$WORK"
# Each round runs LAMMPS, then slmsim; the CPU time (user + system) of each is kept beside the wall
# time: on a shared machine the CPU-time ratio is the steadier one.
for r in $(seq "$ROUNDS"); do
  OMP_NUM_THREADS=1 /usr/bin/time -f "%U %S" -o "cpu.lammps.$r" mpirun --allow-run-as-root --oversubscribe \
    -np "$CORES" lmp -in in.granular -log "log.lammps.$r" -screen none
  mv final.dump "final.dump.$r"
  /usr/bin/time -f "%U %S" -o "cpu.slmsim.$r" "$ROOT/$BUILD/slmsim" -q run slmsim.toml --out "$WORK/out$r" \
    --threads "$CORES"
done
echo "load after: $(cut -d' ' -f1-3 /proc/loadavg)"
/usr/bin/python3 - "$WORK" "$BED" "$STEPS" "$N" "$CORES" "$ROUNDS" <<'PY'
import csv, json, sys
work, bed, steps, n, cores, rounds = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4]), sys.argv[5], int(sys.argv[6])
def com(rows):  # mass centre height (m), masses ~ r^3
    m = [r ** 3 for _, r in rows]
    return sum(z * mi for (z, _), mi in zip(rows, m)) / sum(m)
def cpu(path):
    u, s = open(path).read().split()[-2:]
    return float(u) + float(s)
start = com([(float(r["z"]), float(r["radius"])) for r in csv.DictReader(open(bed)) if r["wall"] == "0"])
print(f"{n} particles, {steps} steps, {cores} core(s)")
for r in range(1, rounds + 1):
    sl = [(float(x["z"]), float(x["radius"])) for x in csv.DictReader(open(f"{work}/out{r}/particles.csv")) if x["wall"] == "0"]
    lines = open(f"{work}/final.dump.{r}").read().split("ITEM: ATOMS")[1].split("\n")[1:]
    lm = [(float(l.split()[3]), float(l.split()[4])) for l in lines if l.strip()]
    log = open(f"{work}/log.lammps.{r}").read().splitlines()
    loop = float(next(l for l in log if l.startswith("Loop time of")).split()[3])
    k = next(i for i, l in enumerate(log) if l.split()[:2] == ["Step", "v_ekin"])
    lke = []
    for l in log[k + 1:]:
        p = l.split()
        if len(p) != 2 or not p[0].isdigit(): break
        lke.append(float(p[1]))
    ske = [float(x["kinetic_energy"]) for x in csv.DictReader(open(f"{work}/out{r}/series.csv"))]
    summary = json.load(open(f"{work}/out{r}/summary.json"))
    sl_rate, lmp_rate = summary["timing"]["particle_steps_per_second"], steps * n / loop
    sl_cpu, lmp_cpu = cpu(f"{work}/cpu.slmsim.{r}"), cpu(f"{work}/cpu.lammps.{r}")
    print(f"round {r}: particle-steps/s (wall) slmsim {sl_rate:.3e}, LAMMPS granular {lmp_rate:.3e}, "
          f"ratio slmsim/LAMMPS = {sl_rate / lmp_rate:.2f}; CPU s (whole process) slmsim {sl_cpu:.1f}, "
          f"LAMMPS {lmp_cpu:.1f}, ratio LAMMPS/slmsim = {lmp_cpu / sl_cpu:.2f}")
    if r == 1:
        print(f"mass centre drop (um): slmsim {1e6 * (start - com(sl)):.3f}, LAMMPS {1e6 * (start - com(lm)):.3f}")
        ps, pl = max(range(len(ske)), key=ske.__getitem__), max(range(len(lke)), key=lke.__getitem__)
        print(f"kinetic energy peak (J): slmsim {ske[ps]:.4e} at row {ps}, LAMMPS {lke[pl]:.4e} at row {pl} "
              f"(rows every {steps // 20} steps)")
        print(f"kinetic energy at the end (J): slmsim {ske[-1]:.4e}, LAMMPS {lke[-1]:.4e}")
        print("kinetic energy series (J), slmsim | LAMMPS:")
        for a, b in zip(ske, lke): print(f"  {a:.4e} | {b:.4e}")
PY
