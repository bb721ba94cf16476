#pragma once
// The composition `evaluate_history_law` of the parts that remember (a tangential spring, rolling
// and twisting resistance) or reach beyond the touching point (JKR cohesion): their functions are in
// their part headers (contact_part_normal.hpp, _tangential, _rolling, _twisting); equations, units
// and sources in docs/dem_contact.md.
//
// Included by dem/contact.cpp only (ContactModel's history entry points are out of line), so a
// change here rebuilds a few files. These parts run on the scalar path only: System evaluates a law
// with any of them contact after contact (pair_pipeline.hpp, `process_pair_chunk_history`,
// `add_wall_forces_history`) instead of the packed AVX2 kernels, so they may branch. With every part
// off the composition reduces to law::evaluate_law's arithmetic (the same operations in the same
// order), and System keeps the packed fast path for it: the plain law's outputs are unchanged.
#include <cmath>

#include "slmsim/dem/contact_law.hpp"

namespace slmsim::dem::law {

/// The law with history at a contact candidate of geometry g (overlap may be negative within the
/// JKR range). Returns false where there is no contact (the history is then reset to zero).
/// `w` is the pair's work of adhesion (J/m²), `range` its cohesion_range() (the JKR pull-off distance
/// |δ_c|, else 0), `dt` the time step that advances the springs.
/// Forces and torques as law::evaluate_law; the history is updated in place.
inline bool evaluate_history_law(const Coefficients& c, const HistoryCoefficients& hc, double w, double range,
                                 const Geometry& g, double reff, double eeff, double meff, double vrx,
                                 double vry, double vrz, double wix, double wiy, double wiz, double wjx,
                                 double wjy, double wjz, double dt, PairHistory& h, Result& out) {
  const double nx = g.nx, ny = g.ny, nz = g.nz, lever_i = g.lever_i, lever_j = g.lever_j;
  // 1. Normal elastic part and contact radius (with cohesion).
  NormalElastic ne;
  if (!normal_elastic_history(hc, w, range, reff, eeff, g.overlap, h, ne)) return false;
  const double a = ne.a;
  // 2. Normal damping (on the contact radius of the normal model) and the normal force.
  const double overlap_rate = -(vrx * nx + vry * ny + vrz * nz);
  const double damping = normal_damping(c, eeff, meff, a);
  const double normal = normal_force(c, ne.elastic, damping, overlap_rate);
  // The normal load that limits friction and rolling: |F_n + 2 F_pulloff| (Thornton 1991; LAMMPS
  // granular's F_ncrit), |F_n| without cohesion.
  const double load = std::fabs(normal + 2.0 * ne.pulloff);
  // 3. Tangential relative velocity at the contact point (as law::evaluate_law).
  const Vector vt = tangential_velocity(c, g, vrx, vry, vrz, wix, wiy, wiz, wjx, wjy, wjz);
  // 4. Tangential force: viscous regularised Coulomb (no history) or a spring with history.
  const double gamma = tangential_gamma(c, damping);
  double kt = 0.0;
  const Vector ft = tangential_force_history(c, hc, g, vt, eeff, a, load, damping, gamma, dt, h, kt);
  const double cx = ny * ft.z - nz * ft.y, cy = nz * ft.x - nx * ft.z, cz = nx * ft.y - ny * ft.x;  // n × F_t
  out = {normal * nx + ft.x, normal * ny + ft.y, normal * nz + ft.z, -lever_i * cx, -lever_i * cy,
         -lever_i * cz,      -lever_j * cx,      -lever_j * cy,      -lever_j * cz};
  // 5. Rolling resistance: a torque against the relative rolling rotation ω_r = (ω_i − ω_j)_t.
  const double ox = wix - wjx, oy = wiy - wjy, oz = wiz - wjz;
  if (hc.rolling != Rolling::none) {
    const Vector m = rolling_torque(hc, g, ox, oy, oz, reff, eeff, meff, a, load, dt, h);
    out.tix += m.x, out.tiy += m.y, out.tiz += m.z;
    out.tjx -= m.x, out.tjy -= m.y, out.tjz -= m.z;
  }
  // 6. Twisting resistance (Marshall 2009).
  if (hc.twisting && kt > 0.0) {
    const double m = twisting_torque(g, ox, oy, oz, kt, gamma, a, c.friction, load, dt, h);
    out.tix += m * nx, out.tiy += m * ny, out.tiz += m * nz;
    out.tjx -= m * nx, out.tjy -= m * ny, out.tjz -= m * nz;
  }
  return true;
}

}  // namespace slmsim::dem::law
