#!/usr/bin/python3
"""Surface temperature at which Hertz-Knudsen-Langmuir evaporation carries off a given absorbed flux
(issue 18, fusion sweep): solves L_v mdot(T) = q for T, with
    mdot = (1 - beta_r) p_sat(T) sqrt(M / (2 pi R T)),  p_sat = p_a exp[(L_v M / R)(1/T_b - 1/T)],
the law and the iron data of [surface_physics] (docs/otm_surface_fluxes.md, materials.md section 8).
For each beam power P it prints the absorbed flux of the beam spot, A P / (pi w^2) (mean over the disc
of radius w) and 2 A P / (pi w^2 (1 - e^-2)) (centre of the Gaussian e^{-2 r^2/w^2} truncated at w,
as the ray sets emit it), the temperature at which evaporation alone balances each, and the
evaporative flux, the recoil pressure 0.54 p_sat and the recession speed mdot/rho at T_b.

Usage: /usr/bin/python3 tools/langmuir_balance.py [--powers 4 6 9 14 22] [--absorptivity 0.75]
       [--radius 20e-6]
"""
import argparse
import math

R_GAS = 8.314462618


def langmuir(T, Lv, M, Tb, pa, beta):
    p = pa * math.exp(Lv * M / R_GAS * (1.0 / Tb - 1.0 / T))
    return p, (1.0 - beta) * p * math.sqrt(M / (2.0 * math.pi * R_GAS * T))


def balance_temperature(q, Lv, M, Tb, pa, beta):
    lo, hi = 1000.0, 20000.0
    for _ in range(200):  # L_v mdot(T) grows monotonically with T: bisection
        mid = 0.5 * (lo + hi)
        if Lv * langmuir(mid, Lv, M, Tb, pa, beta)[1] < q:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--powers", type=float, nargs="+", default=[4.0, 6.0, 9.0, 14.0, 22.0])
    ap.add_argument("--absorptivity", type=float, default=0.75)
    ap.add_argument("--radius", type=float, default=20e-6)
    ap.add_argument("--latent", type=float, default=6.088e6, help="L_v, J/kg (iron)")
    ap.add_argument("--molar-mass", type=float, default=55.845e-3)
    ap.add_argument("--boiling", type=float, default=3134.0)
    ap.add_argument("--anchor", type=float, default=101325.0)
    ap.add_argument("--beta", type=float, default=0.18)
    ap.add_argument("--density", type=float, default=7035.0, help="liquid density for the recession speed")
    a = ap.parse_args()
    args = (a.latent, a.molar_mass, a.boiling, a.anchor, a.beta)
    p_b, m_b = langmuir(a.boiling, *args)
    print(f"at T_b = {a.boiling:.0f} K: L_v mdot = {a.latent * m_b:.3e} W/m2, recoil 0.54 p_sat = {0.54 * p_b:.3e} Pa, "
          f"recession {m_b / a.density:.3e} m/s")
    print("P (W) | mean spot flux (W/m2) | T for it (K) | centre flux (W/m2) | T for it (K)")
    for P in a.powers:
        q_mean = a.absorptivity * P / (math.pi * a.radius**2)
        q_peak = 2.0 * a.absorptivity * P / (math.pi * a.radius**2 * (1.0 - math.exp(-2.0)))
        print(f"{P:g} | {q_mean:.3e} | {balance_temperature(q_mean, *args):.0f} | {q_peak:.3e} | "
              f"{balance_temperature(q_peak, *args):.0f}")


if __name__ == "__main__":
    main()
