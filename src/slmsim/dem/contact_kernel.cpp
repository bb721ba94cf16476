#include "slmsim/dem/contact_kernel.hpp"

#include <cmath>

namespace slmsim::dem {

#if defined(__x86_64__) && !defined(__SANITIZE_ADDRESS__)
__attribute__((target_clones("avx2", "default")))
#endif
double
evaluate_contact_pack(double* data, std::size_t stride, std::size_t count,
                      const ContactModel::Coefficients& c) {
  using P = ContactPack;
  const auto in = [&](int f) -> const double* { return data + static_cast<std::size_t>(f) * stride; };
  const auto out = [&](int f) -> double* { return data + static_cast<std::size_t>(f) * stride; };
  const double* __restrict DX = in(P::dx);
  const double* __restrict DY = in(P::dy);
  const double* __restrict DZ = in(P::dz);
  const double* __restrict VX = in(P::vx);
  const double* __restrict VY = in(P::vy);
  const double* __restrict VZ = in(P::vz);
  const double* __restrict WIX = in(P::wix);
  const double* __restrict WIY = in(P::wiy);
  const double* __restrict WIZ = in(P::wiz);
  const double* __restrict WJX = in(P::wjx);
  const double* __restrict WJY = in(P::wjy);
  const double* __restrict WJZ = in(P::wjz);
  const double* __restrict RS = in(P::radius_sum);
  const double* __restrict RE = in(P::reff);
  const double* __restrict EE = in(P::eeff);
  const double* __restrict ME = in(P::meff);
  const double* __restrict RD = in(P::radius_sq_diff);
  const double* __restrict IR = in(P::inv_min_radius);
  double* __restrict FX = out(P::fx);
  double* __restrict FY = out(P::fy);
  double* __restrict FZ = out(P::fz);
  double* __restrict TIX = out(P::tix);
  double* __restrict TIY = out(P::tiy);
  double* __restrict TIZ = out(P::tiz);
  double* __restrict TJX = out(P::tjx);
  double* __restrict TJY = out(P::tjy);
  double* __restrict TJZ = out(P::tjz);
  const double damping_prefactor = c.damping_prefactor, rotation_factor = c.rotation_factor;
  const double friction = c.friction, tangential_ratio = c.tangential_ratio;
  const double tangential_absolute = c.tangential_absolute;
  const bool absolute = tangential_absolute >= 0.0;
  const double clip = c.clip_attractive ? 0.0 : -HUGE_VAL;
  double max_ratio = 0.0;
#pragma omp simd reduction(max : max_ratio)
  for (std::size_t m = 0; m < count; ++m) {
    // Same operations in the same order as ContactModel::sphere_sphere/evaluate.
    const double dx = DX[m], dy = DY[m], dz = DZ[m];
    const double dist = std::sqrt(dx * dx + dy * dy + dz * dz);
    const double inv_dist = 1.0 / dist;
    const double nx = dx * inv_dist, ny = dy * inv_dist, nz = dz * inv_dist;
    const double lever_i = 0.5 * (dist - RD[m] * inv_dist);
    const double lever_j = dist - lever_i;
    const double overlap = RS[m] - dist;
    const double a = std::sqrt(RE[m] * overlap);
    const double elastic = (4.0 / 3.0) * EE[m] * a * overlap;
    const double vrx = VX[m], vry = VY[m], vrz = VZ[m];
    const double overlap_rate = -(vrx * nx + vry * ny + vrz * nz);
    const double damping = damping_prefactor * std::sqrt(EE[m] * ME[m] * a);
    double normal = elastic + damping * overlap_rate;
    normal = normal < clip ? 0.0 : normal;
    const double sx = (lever_i * WIX[m] + lever_j * WJX[m]) * rotation_factor;
    const double sy = (lever_i * WIY[m] + lever_j * WJY[m]) * rotation_factor;
    const double sz = (lever_i * WIZ[m] + lever_j * WJZ[m]) * rotation_factor;
    const double vcx = vrx - (sy * nz - sz * ny);
    const double vcy = vry - (sz * nx - sx * nz);
    const double vcz = vrz - (sx * ny - sy * nx);
    const double vcn = vcx * nx + vcy * ny + vcz * nz;
    const double vtx = vcx - vcn * nx, vty = vcy - vcn * ny, vtz = vcz - vcn * nz;
    const double vt_norm = std::sqrt(vtx * vtx + vty * vty + vtz * vtz);
    const double gamma = absolute ? tangential_absolute : tangential_ratio * damping;
    const double viscous = gamma * vt_norm, limit = friction * std::fabs(normal);
    const double magnitude = viscous < limit ? viscous : limit;
    const double safe_norm = vt_norm > 0.0 ? vt_norm : 1.0;
    const double scale = vt_norm > 0.0 ? -magnitude / safe_norm : 0.0;
    const double ftx = vtx * scale, fty = vty * scale, ftz = vtz * scale;
    const double cx = ny * ftz - nz * fty, cy = nz * ftx - nx * ftz, cz = nx * fty - ny * ftx;
    FX[m] = normal * nx + ftx;
    FY[m] = normal * ny + fty;
    FZ[m] = normal * nz + ftz;
    TIX[m] = -lever_i * cx;
    TIY[m] = -lever_i * cy;
    TIZ[m] = -lever_i * cz;
    TJX[m] = -lever_j * cx;
    TJY[m] = -lever_j * cy;
    TJZ[m] = -lever_j * cz;
    const double ratio = overlap * IR[m];
    max_ratio = ratio > max_ratio ? ratio : max_ratio;
  }
  return max_ratio;
}

#if defined(__x86_64__) && !defined(__SANITIZE_ADDRESS__)
__attribute__((target_clones("avx2", "default")))
#endif
double
evaluate_wall_pack(double* data, std::size_t stride, std::size_t count, const ContactModel::Coefficients& c) {
  using P = WallPack;
  const auto in = [&](int f) -> const double* { return data + static_cast<std::size_t>(f) * stride; };
  const auto out = [&](int f) -> double* { return data + static_cast<std::size_t>(f) * stride; };
  const double* __restrict NX = in(P::nx);
  const double* __restrict NY = in(P::ny);
  const double* __restrict NZ = in(P::nz);
  const double* __restrict DI = in(P::dist);
  const double* __restrict RA = in(P::radius);
  const double* __restrict EF = in(P::eeff);
  const double* __restrict MF = in(P::meff);
  const double* __restrict VX = in(P::vx);
  const double* __restrict VY = in(P::vy);
  const double* __restrict VZ = in(P::vz);
  const double* __restrict WX = in(P::wx);
  const double* __restrict WY = in(P::wy);
  const double* __restrict WZ = in(P::wz);
  double* __restrict FX = out(P::fx);
  double* __restrict FY = out(P::fy);
  double* __restrict FZ = out(P::fz);
  double* __restrict TX = out(P::tx);
  double* __restrict TY = out(P::ty);
  double* __restrict TZ = out(P::tz);
  const double damping_prefactor = c.damping_prefactor, rotation_factor = c.rotation_factor;
  const double friction = c.friction, tangential_ratio = c.tangential_ratio;
  const double tangential_absolute = c.tangential_absolute;
  const bool absolute = tangential_absolute >= 0.0;
  const double clip = c.clip_attractive ? 0.0 : -HUGE_VAL;
  double max_ratio = 0.0;
#pragma omp simd reduction(max : max_ratio)
  for (std::size_t m = 0; m < count; ++m) {
    // Same operations in the same order as ContactModel::sphere_plane/evaluate (the plane is the
    // second body: lever_j = 0, w_j = 0).
    const double nx = NX[m], ny = NY[m], nz = NZ[m];
    const double dist = DI[m], ri = RA[m];
    const double overlap = ri - dist;
    const double eeff = EF[m];  // 1/(compliance + wall compliance), as in sphere_plane
    const double meff = MF[m];  // 1/inverse mass
    const double lever_i = dist, lever_j = 0.0;
    const double a = std::sqrt(ri * overlap);
    const double elastic = (4.0 / 3.0) * eeff * a * overlap;
    const double vrx = VX[m], vry = VY[m], vrz = VZ[m];
    const double overlap_rate = -(vrx * nx + vry * ny + vrz * nz);
    const double damping = damping_prefactor * std::sqrt(eeff * meff * a);
    double normal = elastic + damping * overlap_rate;
    normal = normal < clip ? 0.0 : normal;
    const double sx = (lever_i * WX[m] + lever_j * 0.0) * rotation_factor;
    const double sy = (lever_i * WY[m] + lever_j * 0.0) * rotation_factor;
    const double sz = (lever_i * WZ[m] + lever_j * 0.0) * rotation_factor;
    const double vcx = vrx - (sy * nz - sz * ny);
    const double vcy = vry - (sz * nx - sx * nz);
    const double vcz = vrz - (sx * ny - sy * nx);
    const double vcn = vcx * nx + vcy * ny + vcz * nz;
    const double vtx = vcx - vcn * nx, vty = vcy - vcn * ny, vtz = vcz - vcn * nz;
    const double vt_norm = std::sqrt(vtx * vtx + vty * vty + vtz * vtz);
    const double gamma = absolute ? tangential_absolute : tangential_ratio * damping;
    const double viscous = gamma * vt_norm, limit = friction * std::fabs(normal);
    const double magnitude = viscous < limit ? viscous : limit;
    const double safe_norm = vt_norm > 0.0 ? vt_norm : 1.0;
    const double scale = vt_norm > 0.0 ? -magnitude / safe_norm : 0.0;
    const double ftx = vtx * scale, fty = vty * scale, ftz = vtz * scale;
    const double cx = ny * ftz - nz * fty, cy = nz * ftx - nx * ftz, cz = nx * fty - ny * ftx;
    FX[m] = normal * nx + ftx;
    FY[m] = normal * ny + fty;
    FZ[m] = normal * nz + ftz;
    TX[m] = -lever_i * cx;
    TY[m] = -lever_i * cy;
    TZ[m] = -lever_i * cz;
    const double ratio = overlap / ri;
    max_ratio = ratio > max_ratio ? ratio : max_ratio;
  }
  return max_ratio;
}

}  // namespace slmsim::dem
