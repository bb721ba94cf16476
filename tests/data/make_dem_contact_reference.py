#!/usr/bin/env python3
"""Writes dem_contact_reference.csv: contact forces and torques of the DEM contact law (Hertz
normal spring, normal damping, viscous regularised Coulomb friction) computed here from the
formulas, independently of the C++ code, for tests/unit/test_dem_contact_reference.cpp.

The formulas (docs/theory.md and src/slmsim/dem/contact.hpp give their sources):
  n = (x_i - x_j)/|x_i - x_j|,  delta = r_i + r_j - |x_i - x_j|
  1/R* = 1/r_i + 1/r_j,  1/E* = (1 - nu_i^2)/E_i + (1 - nu_j^2)/E_j,  1/m* = 1/m_i + 1/m_j
  a = sqrt(R* delta),  F_el = 4/3 E* sqrt(R*) delta^(3/2)
  damping d:  thesis  2 zeta sqrt(m* k_t), k_t = 2 E* a   (zeta times the critical damping)
              tsuji   sqrt(2) alpha(e) sqrt(m* k_n), k_n = 4/3 E* a   (Tsuji et al. 1992)
              none    0
  F_n = F_el + d ddelta/dt, ddelta/dt = -(v_i - v_j).n  (optionally clipped at 0)
  contact point on the radical plane: l_i = (|d| - (r_j^2 - r_i^2)/|d|)/2 from x_i, l_j = |d| - l_i
  velocity of the contact point on i: v_i + w_i x (-l_i n), on j: v_j + w_j x (l_j n)
  v_t = tangential part of their difference; F_t = -min(gamma |v_t|, mu |F_n|) v_t/|v_t|,
  gamma = ratio * d or an absolute value
  F (on i) = F_n n + F_t,  tau_i = (-l_i n) x F_t,  tau_j = (l_j n) x (-F_t)
  plane through p with inward normal n: dist = (x_i - p).n, delta = r_i - dist, R* = r_i,
  1/E* = (1 - nu_i^2)/E_i + (1 - nu_w^2)/E_w, m* = m_i, contact point at l_i = dist, the plane at rest.
Masses are rho 4/3 pi r^3. Run: python3 tests/data/make_dem_contact_reference.py > tests/data/dem_contact_reference.csv
"""
import math
import random

BOX = 0.02  # open box [0, BOX]^3 (floor and four sides), as dem::open_box_walls
WALLS = [((0, 0, 0), (0, 0, 1)), ((0, 0, 0), (1, 0, 0)), ((BOX, BOX, BOX), (-1, 0, 0)),
         ((0, 0, 0), (0, 1, 0)), ((BOX, BOX, BOX), (0, -1, 0))]

# model: damping, zeta, restitution, friction, tangential ratio, tangential absolute, rotation, clip
MODELS = {
    "thesis": ("thesis", 0.7, 0.5, 0.3, 1.0, -1.0, 1, 0),
    "tsuji": ("tsuji", 0.7, 0.5, 0.5, 1.0, 2e-3, 1, 0),
    "undamped": ("none", 0.7, 0.5, 0.4, 1.0, 5e-4, 0, 0),
    "clipped": ("thesis", 0.3, 0.5, 0.8, 2.5, -1.0, 1, 1),
}
WALL_MODULUS = {"thesis": 211e9, "tsuji": 211e6, "undamped": 70e9, "clipped": 211e6}


def add(a, b): return [a[k] + b[k] for k in range(3)]
def sub(a, b): return [a[k] - b[k] for k in range(3)]
def scale(a, s): return [a[k] * s for k in range(3)]
def dot(a, b): return sum(a[k] * b[k] for k in range(3))
def cross(a, b): return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
def norm(a): return math.sqrt(dot(a, a))
def mass(r, rho): return rho * 4.0 / 3.0 * math.pi * r ** 3


def tsuji_alpha(e):
    c = [1.2728, -4.2783, 11.087, -22.348, 27.467, -18.022, 4.8218]
    return sum(ck * e ** k for k, ck in enumerate(c))


def law(model, n, delta, reff, eeff, meff, li, lj, vi, vj, wi, wj):
    damping, zeta, e, mu, ratio, absolute, rotation, clip = MODELS[model]
    a = math.sqrt(reff * delta)
    elastic = 4.0 / 3.0 * eeff * math.sqrt(reff) * delta ** 1.5
    if damping == "thesis":
        d = 2.0 * zeta * math.sqrt(meff * 2.0 * eeff * a)
    elif damping == "tsuji":
        d = math.sqrt(2.0) * tsuji_alpha(e) * math.sqrt(meff * 4.0 / 3.0 * eeff * a)
    else:
        d = 0.0
    fn = elastic + d * -dot(sub(vi, vj), n)
    if clip and fn < 0.0:
        fn = 0.0
    ci = add(vi, cross(wi, scale(n, -li))) if rotation else vi
    cj = add(vj, cross(wj, scale(n, lj))) if rotation else vj
    vc = sub(ci, cj)
    vt = sub(vc, scale(n, dot(vc, n)))
    gamma = absolute if absolute >= 0.0 else ratio * d
    vtn = norm(vt)
    ft = scale(vt, -min(gamma * vtn, mu * abs(fn)) / vtn) if vtn > 0.0 else [0.0, 0.0, 0.0]
    force = add(scale(n, fn), ft)
    ti = cross(scale(n, -li), ft)
    tj = cross(scale(n, lj), scale(ft, -1.0))
    return force, ti, tj


def unit(rng):
    while True:
        v = [rng.uniform(-1, 1) for _ in range(3)]
        if 0.1 < norm(v) <= 1.0:
            return scale(v, 1.0 / norm(v))


def vec(rng, s): return [rng.uniform(-s, s) for _ in range(3)]


def main():
    rng = random.Random(20261219)
    fields = ["model", "wall", "j_static", "ri", "rj", "Ei", "nui", "Ej", "nuj", "rhoi", "rhoj", "Ewall", "nuwall",
              "xi", "yi", "zi", "xj", "yj", "zj", "vix", "viy", "viz", "vjx", "vjy", "vjz",
              "wix", "wiy", "wiz", "wjx", "wjy", "wjz",
              "fx", "fy", "fz", "tix", "tiy", "tiz", "tjx", "tjy", "tjz", "overlap"]
    print("# DEM contact reference data, written by make_dem_contact_reference.py (formulas in its docstring).")
    print("# wall = -1: sphere i against sphere j; wall = k: sphere i against wall k of the open box [0, %g]^3" % BOX)
    print("# (0 floor, 1 x = 0, 2 x = box, 3 y = 0, 4 y = box). Forces on i (N), torques on i and j (N m), SI units.")
    print(",".join(fields))
    slot = 0
    for model in MODELS:
        for case in range(16):
            ri, rj = rng.uniform(40e-6, 80e-6), rng.uniform(40e-6, 80e-6)
            Ei, Ej = rng.choice([211e9, 211e6, 70e9]), rng.choice([211e9, 211e6, 110e9])
            nui, nuj = rng.uniform(0.25, 0.35), rng.uniform(0.25, 0.35)
            rhoi, rhoj = rng.choice([7874.0, 4430.0]), rng.choice([7874.0, 2700.0])
            Ewall, nuwall = WALL_MODULUS[model], 0.29  # one wall material per model (one System)
            j_static = 1 if case % 5 == 4 else 0
            speed = rng.choice([1e-3, 0.1, 1.0])
            vi, vj = vec(rng, speed), vec(rng, speed) if not j_static else [0.0, 0.0, 0.0]
            wi, wj = vec(rng, 2e3), vec(rng, 2e3) if not j_static else [0.0, 0.0, 0.0]
            if model == "clipped" and case % 2 == 0:
                vi, vj = scale(vi, 0.0), scale(vj, 0.0)
            # the first 11 cases: pairs; the last 5: one per wall
            if case < 11:
                n = unit(rng)
                delta = (ri + rj) * rng.choice([1e-5, 1e-4, 1e-3, 5e-3])
                dist = ri + rj - delta
                xj = [0.002 + 0.001 * (slot % 16), 0.002 + 0.001 * (slot // 16), 0.010]
                slot += 1
                xi = add(xj, scale(n, dist))
                # the law at the stored (rounded) positions
                d = sub(xi, xj)
                dist = norm(d)
                n = scale(d, 1.0 / dist)
                delta = ri + rj - dist
                if model == "clipped" and case % 2 == 0:
                    vi = scale(n, 0.5)  # separating fast: a net attractive normal force
                mi, mj = mass(ri, rhoi), mass(rj, rhoj)
                reff = ri * rj / (ri + rj)
                eeff = 1.0 / ((1 - nui ** 2) / Ei + (1 - nuj ** 2) / Ej)
                meff = mi if j_static else mi * mj / (mi + mj)
                li = 0.5 * (dist - (rj * rj - ri * ri) / dist)
                f, ti, tj = law(model, n, delta, reff, eeff, meff, li, dist - li, vi, vj, wi, wj)
                wall = -1
            else:
                wall = case - 11
                j_static = 0
                point, n = WALLS[wall]
                delta = ri * rng.choice([1e-5, 1e-4, 1e-3])
                dist = ri - delta
                # a spot on the wall far from the others: the wall's own axis pair, shifted per model
                u = 0.004 + 0.003 * list(MODELS).index(model)
                spot = {0: [u, 0.010, 0.0], 1: [0.0, u, 0.006], 2: [BOX, u, 0.006],
                        3: [u, 0.0, 0.006], 4: [u, BOX, 0.006]}[wall]
                xi = add(spot, scale(n, dist))
                dist = dot(sub(xi, point), n)
                delta = ri - dist
                xj = [0.0, 0.0, 0.0]
                vj, wj = [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]
                mi = mass(ri, rhoi)
                eeff = 1.0 / ((1 - nui ** 2) / Ei + (1 - nuwall ** 2) / Ewall)
                f, ti, tj = law(model, list(map(float, n)), delta, ri, eeff, mi, dist, 0.0, vi, vj, wi, wj)
                tj = [0.0, 0.0, 0.0]
            row = [model, wall, j_static, ri, rj, Ei, nui, Ej, nuj, rhoi, rhoj, Ewall, nuwall] + xi + xj + vi + vj + wi + wj
            row += f + ti + tj + [delta]
            print(",".join(repr(v) if isinstance(v, float) else str(v) for v in row))


if __name__ == "__main__":
    main()
