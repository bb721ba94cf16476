#pragma once
// The parts of the contact law that remember (a tangential spring, rolling and twisting
// resistance) or reach beyond the touching point (JKR cohesion), and their composition
// `evaluate_history_law`. Equations, units and sources: docs/dem_contact.md.
//
// Included by dem/contact.cpp and dem/history_pipeline.cpp only (ContactModel's history entry
// points are out of line), so a change here rebuilds a few files. Their switches
// (law::Cohesion, law::Tangential, law::Rolling) and coefficients (law::HistoryCoefficients) are in
// contact_law.hpp. These parts run on the scalar path only: System evaluates a law with any of them contact
// after contact (pair_pipeline.hpp, `process_pair_chunk_history`, `add_wall_forces_history`)
// instead of the packed AVX2 kernels, so they may branch. With every part off the composition
// reduces to law::evaluate_law's arithmetic (the same operations in the same order), and System
// keeps the packed fast path for it: the plain law's outputs are unchanged.
#include <cmath>

#include "slmsim/dem/contact_law.hpp"

namespace slmsim::dem::law {

inline constexpr double kPi = 3.14159265358979323846;

/// JKR: the critical contact radius a_c = (π w R*²/(8E*))^{1/3} where dδ/da = 0, and the
/// pull-off overlap δ_c = −3 a_c²/R* (< 0) at which a receding contact breaks.
inline double jkr_pulloff_overlap(double w, double reff, double eeff) {
  const double ac = std::cbrt(kPi * w * reff * reff / (8.0 * eeff));
  return -3.0 * ac * ac / reff;
}

/// JKR contact radius a(δ) on the stable branch (a > a_c): the root of
/// δ = a²/R* − √(2π w a/E*). Newton's method in u = √a on f(u) = u⁴/R* − c u − δ,
/// c = √(2π w/E*), from u₀ = max((2cR*)^{1/3}, (2R*|δ|)^{1/4}), where f(u₀) ≥ 0; f is convex and
/// increasing right of the root, so the iterates decrease monotonically onto it.
inline double jkr_contact_radius(double w, double reff, double eeff, double overlap) {
  const double c = std::sqrt(2.0 * kPi * w / eeff);
  double u = std::fmax(std::cbrt(2.0 * c * reff), std::sqrt(std::sqrt(2.0 * reff * std::fabs(overlap))));
  for (int k = 0; k < 60; ++k) {
    const double u3 = u * u * u;
    const double f = u3 * u / reff - c * u - overlap;
    const double step = f / (4.0 * u3 / reff - c);
    u -= step;
    // Exact arithmetic gives steps > 0 down to the root; stop when rounding ends the descent.
    if (!(step > 1e-15 * u)) break;
  }
  return u * u;
}

/// JKR normal force (repulsive positive) at contact radius a: 4E*a³/(3R*) − √(8π w E* a³).
inline double jkr_force(double w, double reff, double eeff, double a) {
  const double a3 = a * a * a;
  return 4.0 * eeff * a3 / (3.0 * reff) - std::sqrt(8.0 * kPi * w * eeff * a3);
}

/// The range of the contact beyond touching (m, ≥ 0): |δ_c| for JKR, 0 otherwise.
inline double cohesion_range(const HistoryCoefficients& h, double w, double reff, double eeff) {
  return h.cohesion == Cohesion::jkr && w > 0.0 ? -jkr_pulloff_overlap(w, reff, eeff) : 0.0;
}

/// Keeps a history vector in the tangent plane of the current normal n with its length
/// (the contact rotated since the last step).
inline void rotate_into_plane(double* s, double nx, double ny, double nz) {
  const double before = s[0] * s[0] + s[1] * s[1] + s[2] * s[2];
  if (before == 0.0) return;
  const double sn = s[0] * nx + s[1] * ny + s[2] * nz;
  s[0] -= sn * nx, s[1] -= sn * ny, s[2] -= sn * nz;
  const double after = s[0] * s[0] + s[1] * s[1] + s[2] * s[2];
  const double f = after > 0.0 ? std::sqrt(before / after) : 0.0;
  s[0] *= f, s[1] *= f, s[2] *= f;
}

/// The law with history at a contact candidate of geometry g (overlap may be negative within the
/// JKR range). Returns false where there is no contact (the history is then reset to zero).
/// `w` is the pair's work of adhesion (J/m²), `dt` the time step that advances the springs.
/// Forces and torques as law::evaluate_law; the history is updated in place.
inline bool evaluate_history_law(const Coefficients& c, const HistoryCoefficients& hc, double w,
                                 const Geometry& g, double reff, double eeff, double meff, double vrx,
                                 double vry, double vrz, double wix, double wiy, double wiz, double wjx,
                                 double wjy, double wjz, double dt, PairHistory& h, Result& out) {
  const double nx = g.nx, ny = g.ny, nz = g.nz, lever_i = g.lever_i, lever_j = g.lever_j;
  const double overlap = g.overlap;
  // 1. Normal elastic part and contact radius (with cohesion).
  double a, elastic, pulloff = 0.0;
  if (hc.cohesion == Cohesion::jkr && w > 0.0) {
    const bool touching = overlap > 0.0 || (h.contact != 0.0 && overlap > jkr_pulloff_overlap(w, reff, eeff));
    if (!touching) {
      h = PairHistory{};
      return false;
    }
    a = jkr_contact_radius(w, reff, eeff, overlap);
    elastic = jkr_force(w, reff, eeff, a);
    pulloff = 1.5 * kPi * w * reff;
  } else {
    if (!(overlap > 0.0)) {
      h = PairHistory{};
      return false;
    }
    a = hertz_contact_radius(reff, overlap);
    elastic = hertz_elastic_force(eeff, a, overlap);
    if (hc.cohesion == Cohesion::dmt) {
      pulloff = 2.0 * kPi * w * reff;
      elastic -= pulloff;
    }
  }
  h.contact = 1.0;
  // 2. Normal damping (on the contact radius of the normal model) and the normal force.
  const double overlap_rate = -(vrx * nx + vry * ny + vrz * nz);
  const double damping = normal_damping(c, eeff, meff, a);
  const double normal = normal_force(c, elastic, damping, overlap_rate);
  // The normal load that limits friction and rolling: |F_n + 2 F_pulloff| (Thornton 1991; LAMMPS
  // granular's F_ncrit), |F_n| without cohesion.
  const double load = std::fabs(normal + 2.0 * pulloff);
  // 3. Tangential relative velocity at the contact point (as law::evaluate_law).
  const Vector vt = tangential_velocity(c, g, vrx, vry, vrz, wix, wiy, wiz, wjx, wjy, wjz);
  const double vtx = vt.x, vty = vt.y, vtz = vt.z;
  // 4. Tangential force: viscous regularised Coulomb (no history) or a spring with history.
  Vector ft;
  const double gamma = c.tangential_absolute >= 0.0 ? c.tangential_absolute : c.tangential_ratio * damping;
  double kt = 0.0;
  if (hc.tangential == Tangential::viscous) {
    ft = tangential_force(c, vtx, vty, vtz, load, damping);
  } else {
    kt = hc.tangential == Tangential::linear_spring ? hc.tangential_stiffness
                                                    : hc.tangential_stiffness_ratio * 2.0 * eeff * a;
    double* xi = h.tangential;
    rotate_into_plane(xi, nx, ny, nz);
    xi[0] += vtx * dt, xi[1] += vty * dt, xi[2] += vtz * dt;
    ft = {-kt * xi[0] - gamma * vtx, -kt * xi[1] - gamma * vty, -kt * xi[2] - gamma * vtz};
    const double trial = std::sqrt(ft.x * ft.x + ft.y * ft.y + ft.z * ft.z), limit = c.friction * load;
    if (trial > limit) {  // sliding: the force on the Coulomb cone, the spring stretched to match
      const double f = limit / trial;
      ft = {ft.x * f, ft.y * f, ft.z * f};
      xi[0] = -(ft.x + gamma * vtx) / kt, xi[1] = -(ft.y + gamma * vty) / kt,
      xi[2] = -(ft.z + gamma * vtz) / kt;
    }
  }
  const double cx = ny * ft.z - nz * ft.y, cy = nz * ft.x - nx * ft.z, cz = nx * ft.y - ny * ft.x;  // n × F_t
  out = {normal * nx + ft.x, normal * ny + ft.y, normal * nz + ft.z, -lever_i * cx, -lever_i * cy,
         -lever_i * cz,      -lever_j * cx,      -lever_j * cy,      -lever_j * cz};
  // 5. Rolling resistance: a torque against the relative rolling rotation ω_r = (ω_i − ω_j)_t.
  const double ox = wix - wjx, oy = wiy - wjy, oz = wiz - wjz;
  if (hc.rolling != Rolling::none) {
    const double on = ox * nx + oy * ny + oz * nz;
    const double rx = ox - on * nx, ry = oy - on * ny, rz = oz - on * nz;
    const double limit = hc.rolling_friction * reff * load;
    double mx, my, mz;
    if (hc.rolling == Rolling::constant_torque) {
      const double rn = std::sqrt(rx * rx + ry * ry + rz * rz);
      const double s = rn > 0.0 ? -limit / rn : 0.0;
      mx = rx * s, my = ry * s, mz = rz * s;
    } else {  // EPSD: elastic spring up to the limit torque, damped while elastic
      const double kn = 2.0 * eeff * a;
      const double kr =
          hc.rolling_stiffness_factor * hc.rolling_friction * hc.rolling_friction * kn * reff * reff;
      double* th = h.rolling;
      rotate_into_plane(th, nx, ny, nz);
      th[0] += rx * dt, th[1] += ry * dt, th[2] += rz * dt;
      mx = -kr * th[0], my = -kr * th[1], mz = -kr * th[2];
      const double mk = std::sqrt(mx * mx + my * my + mz * mz);
      if (mk > limit) {  // fully mobilised: the limit torque, no damping (Ai et al. 2011, f = 0)
        const double f = limit / mk;
        mx *= f, my *= f, mz *= f;
        th[0] = -mx / kr, th[1] = -my / kr, th[2] = -mz / kr;
      } else {
        const double cr = hc.rolling_damping_ratio * 2.0 * std::sqrt(1.4 * meff * reff * reff * kr);
        mx -= cr * rx, my -= cr * ry, mz -= cr * rz;
      }
    }
    out.tix += mx, out.tiy += my, out.tiz += mz;
    out.tjx -= mx, out.tjy -= my, out.tjz -= mz;
  }
  // 6. Twisting resistance (Marshall 2009): k_tw = ½ k_t a², γ_tw = ½ γ_t a², limit ⅔ a μ F_n.
  if (hc.twisting && kt > 0.0) {
    const double spin = ox * nx + oy * ny + oz * nz;
    const double ktw = 0.5 * kt * a * a, gtw = 0.5 * gamma * a * a, limit = 2.0 / 3.0 * a * c.friction * load;
    h.twist += spin * dt;
    double m = -ktw * h.twist - gtw * spin;
    if (std::fabs(m) > limit) {
      m = m > 0.0 ? limit : -limit;
      h.twist = -(m + gtw * spin) / ktw;
    }
    out.tix += m * nx, out.tiy += m * ny, out.tiz += m * nz;
    out.tjx -= m * nx, out.tjy -= m * ny, out.tjz -= m * nz;
  }
  return true;
}

}  // namespace slmsim::dem::law
