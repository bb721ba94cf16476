#!/usr/bin/env python3
"""Writes dem_contact_history_reference.csv: forces, torques and the updated history of the DEM
contact law with its parts with history or range (tangential spring, rolling and twisting
resistance, JKR/DMT cohesion), for every combination of the parts, computed here from the formulas,
independently of the C++ code (the JKR contact radius by bisection, the C++ code uses Newton's
method), for tests/unit/test_dem_contact_history_reference.cpp.

The formulas (docs/dem_contact.md gives their sources); the plain law's notation as in
make_dem_contact_reference.py:
  normal  hertz: F_e = 4/3 E* a delta, a = sqrt(R* delta), contact while delta > 0
          dmt:   F_e = hertz - 2 pi w R*, F_po = 2 pi w R*
          jkr:   delta = a^2/R* - sqrt(2 pi w a/E*) (a > a_c), F_e = 4 E* a^3/(3 R*) - sqrt(8 pi w E* a^3),
                 F_po = 3/2 pi w R*; contact while delta > 0, or while it was in contact and
                 delta > delta_c = -3 a_c^2/R*, a_c^3 = pi w R*^2/(8 E*)
  damping d = sqrt(2) alpha(e) sqrt(m* 4/3 E* a) (Tsuji), F_n = F_e + d ddelta/dt, load = |F_n + 2 F_po|
  tangential viscous: F_t = -min(gamma |v_t|, mu load) v_t/|v_t|, gamma = ratio d
          spring: xi projected on the tangent plane keeping |xi|, xi += v_t dt, F_t = -k_t xi - gamma v_t,
                  k_t = k (linear) or kappa 2 E* a (Mindlin); if |F_t| > mu load: F_t scaled to mu load,
                  xi = -(F_t + gamma v_t)/k_t
  rolling  w_r = tangential part of w_i - w_j, limit M_max = mu_r R* load
          constant torque: M = -M_max w_r/|w_r|
          epsd: k_r = 2.25 mu_r^2 (2 E* a) R*^2, theta projected as xi, theta += w_r dt, M = -k_r theta;
                if |M| > M_max: M scaled to M_max, theta = -M/k_r; else M -= eta 2 sqrt(1.4 m* R*^2 k_r) w_r
          torque M on i, -M on j
  twisting (with a spring): W = (w_i - w_j).n, k_tw = k_t a^2/2, g_tw = gamma a^2/2,
          limit 2/3 a mu load, phi += W dt, M = -k_tw phi - g_tw W, clipped (phi = -(M + g_tw W)/k_tw),
          torque M n on i, -M n on j
History slot: contact radius a (> 0 while established, else 0; an established input has 1, a
start far from the root for JKR's warm-started Newton), xi (3), theta (3), phi. Run:
  python3 tests/data/make_dem_contact_history_reference.py > tests/data/dem_contact_history_reference.csv
"""
import math
import random

BOX = 0.02
WALLS = [((0, 0, 0), (0, 0, 1)), ((0, 0, 0), (1, 0, 0)), ((BOX, BOX, BOX), (-1, 0, 0)),
         ((0, 0, 0), (0, 1, 0)), ((BOX, BOX, BOX), (0, -1, 0))]
# Parameters shared by every model (the C++ test uses the same).
E_RESTITUTION, MU, T_RATIO, K_LINEAR, KAPPA = 0.6, 0.4, 0.5, 50.0, 0.8
MU_R, R_FACTOR, ETA_R, W_PAIR, W_WALL, DT = 0.08, 2.25, 0.3, 0.05, 0.03, 1e-7
EWALL, NUWALL = 211e9, 0.29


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


def models():
    out = []
    for tangential in ("viscous", "linear", "mindlin"):
        for rolling in ("none", "constant", "epsd"):
            for cohesion in ("none", "dmt", "jkr"):
                for twist in ((0, 1) if tangential != "viscous" else (0,)):
                    out.append("-".join([tangential, rolling, cohesion] + (["twist"] if twist else [])))
    return out


def jkr_range(w, R, E):
    ac = (math.pi * w * R * R / (8 * E)) ** (1 / 3)
    return ac, -3 * ac * ac / R


def jkr_radius(w, R, E, delta):
    ac, _ = jkr_range(w, R, E)
    f = lambda a: a * a / R - math.sqrt(2 * math.pi * w * a / E) - delta
    lo, hi = ac, ac
    while f(hi) < 0:
        hi *= 2
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if f(mid) < 0:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def in_plane(s, n):
    before = norm(s)
    if before == 0:
        return list(s)
    p = sub(s, scale(n, dot(s, n)))
    return scale(p, before / norm(p)) if norm(p) > 0 else [0.0, 0.0, 0.0]


def law(model, n, delta, reff, eeff, meff, li, lj, vi, vj, wi, wj, w, h):
    parts = model.split("-")
    tangential, rolling, cohesion, twist = parts[0], parts[1], parts[2], len(parts) > 3
    h = list(h)
    pulloff = 0.0
    if cohesion == "jkr":
        _, dc = jkr_range(w, reff, eeff)
        if not (delta > 0 or (h[0] != 0 and delta > dc)):
            return None
        a = jkr_radius(w, reff, eeff, delta)
        fe = 4 * eeff * a ** 3 / (3 * reff) - math.sqrt(8 * math.pi * w * eeff * a ** 3)
        pulloff = 1.5 * math.pi * w * reff
    else:
        if delta <= 0:
            return None
        a = math.sqrt(reff * delta)
        fe = 4.0 / 3.0 * eeff * a * delta
        if cohesion == "dmt":
            pulloff = 2 * math.pi * w * reff
            fe -= pulloff
    h[0] = a  # the slot keeps the contact radius (> 0 while established; JKR's next Newton start)
    d = math.sqrt(2.0) * tsuji_alpha(E_RESTITUTION) * math.sqrt(meff * 4.0 / 3.0 * eeff * a)
    fn = fe + d * -dot(sub(vi, vj), n)
    load = abs(fn + 2 * pulloff)
    vc = sub(add(vi, cross(wi, scale(n, -li))), add(vj, cross(wj, scale(n, lj))))
    vt = sub(vc, scale(n, dot(vc, n)))
    gamma = T_RATIO * d
    kt = 0.0
    if tangential == "viscous":
        vtn = norm(vt)
        ft = scale(vt, -min(gamma * vtn, MU * load) / vtn) if vtn > 0 else [0.0, 0.0, 0.0]
    else:
        kt = K_LINEAR if tangential == "linear" else KAPPA * 2 * eeff * a
        xi = add(in_plane(h[1:4], n), scale(vt, DT))
        ft = sub(scale(xi, -kt), scale(vt, gamma))
        if norm(ft) > MU * load:
            ft = scale(ft, MU * load / norm(ft))
            xi = scale(add(ft, scale(vt, gamma)), -1 / kt)
        h[1:4] = xi
    force = add(scale(n, fn), ft)
    ti = cross(scale(n, -li), ft)
    tj = cross(scale(n, lj), scale(ft, -1.0))
    om = sub(wi, wj)
    if rolling != "none":
        wr = sub(om, scale(n, dot(om, n)))
        limit = MU_R * reff * load
        if rolling == "constant":
            M = scale(wr, -limit / norm(wr)) if norm(wr) > 0 else [0.0, 0.0, 0.0]
        else:
            kr = R_FACTOR * MU_R ** 2 * 2 * eeff * a * reff ** 2
            th = add(in_plane(h[4:7], n), scale(wr, DT))
            M = scale(th, -kr)
            if norm(M) > limit:
                M = scale(M, limit / norm(M))
                th = scale(M, -1 / kr)
            else:
                M = sub(M, scale(wr, ETA_R * 2 * math.sqrt(1.4 * meff * reff ** 2 * kr)))
            h[4:7] = th
        ti, tj = add(ti, M), sub(tj, M)
    if twist:
        spin = dot(om, n)
        ktw, gtw, limit = 0.5 * kt * a * a, 0.5 * gamma * a * a, 2.0 / 3.0 * a * MU * load
        phi = h[7] + spin * DT
        m = -ktw * phi - gtw * spin
        if abs(m) > limit:
            m = math.copysign(limit, m)
            phi = -(m + gtw * spin) / ktw
        h[7] = phi
        ti, tj = add(ti, scale(n, m)), sub(tj, scale(n, m))
    return force, ti, tj, h


def unit(rng):
    while True:
        v = [rng.uniform(-1, 1) for _ in range(3)]
        if 0.1 < norm(v) <= 1.0:
            return scale(v, 1.0 / norm(v))


def vec(rng, s): return [rng.uniform(-s, s) for _ in range(3)]


def history_in(rng, case, scale_xi):
    """Even cases: a fresh contact (zero history); odd: an established one."""
    if case % 2 == 0:
        return [0.0] * 8
    return [1.0] + vec(rng, scale_xi) + vec(rng, 1e-4) + [rng.uniform(-1e-3, 1e-3)]


def main():
    rng = random.Random(20261220)
    fields = (["model", "wall", "j_static", "ri", "rj", "Ei", "nui", "Ej", "nuj", "rhoi", "rhoj", "Ewall", "nuwall"]
              + ["xi", "yi", "zi", "xj", "yj", "zj", "vix", "viy", "viz", "vjx", "vjy", "vjz",
                 "wix", "wiy", "wiz", "wjx", "wjy", "wjz", "dt"]
              + ["h%d_in" % k for k in range(8)]
              + ["fx", "fy", "fz", "tix", "tiy", "tiz", "tjx", "tjy", "tjz", "overlap"]
              + ["h%d_out" % k for k in range(8)])
    print("# DEM contact reference data with history, written by make_dem_contact_history_reference.py")
    print("# (formulas and shared parameters in its docstring). wall = -1: sphere i against sphere j; wall = k:")
    print("# sphere i against wall k of the open box [0, %g]^3. SI units; history h0 contact radius (m), h1-3 xi (m)," % BOX)
    print("# h4-6 theta (rad), h7 phi (rad).")
    print(",".join(fields))
    slot = 0
    for mi_, model in enumerate(models()):
        cohesion = model.split("-")[2]
        for case in range(6):
            ri, rj = rng.uniform(10e-6, 30e-6), rng.uniform(10e-6, 30e-6)
            Ei, Ej = rng.choice([211e9, 211e6]), rng.choice([211e9, 110e9])
            nui, nuj = rng.uniform(0.25, 0.35), rng.uniform(0.25, 0.35)
            rhoi, rhoj = rng.choice([7874.0, 4430.0]), rng.choice([7874.0, 8000.0])
            j_static = 1 if case == 3 else 0
            speed = rng.choice([1e-3, 0.05])
            vi, vj = vec(rng, speed), (vec(rng, speed) if not j_static else [0.0, 0.0, 0.0])
            wi, wj = vec(rng, 500.0), (vec(rng, 500.0) if not j_static else [0.0, 0.0, 0.0])
            h0 = history_in(rng, case, rng.choice([1e-10, 1e-7]))
            if case < 4:
                wall, w = -1, W_PAIR
                mi, mj = mass(ri, rhoi), mass(rj, rhoj)
                reff = ri * rj / (ri + rj)
                eeff = 1.0 / ((1 - nui ** 2) / Ei + (1 - nuj ** 2) / Ej)
                meff = mi if j_static else mi * mj / (mi + mj)
                delta = (ri + rj) * rng.choice([1e-5, 1e-4, 1e-3])
                if cohesion == "jkr" and case % 2 == 1:
                    delta = 0.5 * jkr_range(w, reff, eeff)[1]  # inside the range, beyond touching
                n = unit(rng)
                xj = [0.002 + 0.001 * (slot % 16), 0.002 + 0.001 * (slot // 16 % 16), 0.004 + 0.001 * (slot // 256)]
                slot += 1
                xi = add(xj, scale(n, ri + rj - delta))
                dvec = sub(xi, xj)
                dist = norm(dvec)
                n = scale(dvec, 1 / dist)
                delta = ri + rj - dist
                li = 0.5 * (dist - (rj * rj - ri * ri) / dist)
                lj = dist - li
            else:
                wall, w, j_static = (0 if case == 4 else 1 + mi_ % 4), W_WALL, 0
                point, nw = WALLS[wall]
                n = list(map(float, nw))
                reff = ri
                eeff = 1.0 / ((1 - nui ** 2) / Ei + (1 - NUWALL ** 2) / EWALL)
                meff = mass(ri, rhoi)
                delta = ri * rng.choice([1e-5, 1e-4])
                if cohesion == "jkr" and case % 2 == 1:
                    delta = 0.5 * jkr_range(w, reff, eeff)[1]
                u = 0.002 + 0.0002 * mi_
                spot = {0: [u, 0.015, 0.0], 1: [0.0, u, 0.015], 2: [BOX, u, 0.015],
                        3: [u, 0.0, 0.015], 4: [u, BOX, 0.015]}[wall]
                xi = add(spot, scale(n, ri - delta))
                dist = dot(sub(xi, point), n)
                delta = ri - dist
                li, lj = dist, 0.0
                xj, vj, wj = [0.0] * 3, [0.0] * 3, [0.0] * 3
            r = law(model, n, delta, reff, eeff, meff, li, lj, vi, vj, wi, wj, w, h0)
            assert r is not None, (model, case)
            f, ti, tj, h1 = r
            if wall >= 0:
                tj = [0.0, 0.0, 0.0]
            row = [model, wall, j_static, ri, rj, Ei, nui, Ej, nuj, rhoi, rhoj, EWALL, NUWALL]
            row += xi + xj + vi + vj + wi + wj + [DT] + h0 + f + ti + tj + [delta] + h1
            print(",".join(repr(v) if isinstance(v, float) else str(v) for v in row))


if __name__ == "__main__":
    main()
