#include "slmsim/dem/contact_kernel.hpp"

#include <cmath>

#include "slmsim/core/error.hpp"
#include "slmsim/dem/contact_law.hpp"

namespace slmsim::dem {

namespace {

// The loops are written once and instantiated per variant by the wrappers below (the law's
// parts are inlined into each, then vectorised with that variant's instructions).
[[gnu::always_inline]] inline double contact_pack_loop(double* data, std::size_t stride, std::size_t count,
                                                       const law::Coefficients& c) {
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
  const law::Coefficients k = c;
  double max_ratio = 0.0;
#pragma omp simd reduction(max : max_ratio)
  for (std::size_t m = 0; m < count; ++m) {
    const law::Geometry g = law::sphere_geometry(DX[m], DY[m], DZ[m], RS[m], RD[m]);
    law::PairHistory history;
    const law::Result r = law::evaluate_law(k, g, RE[m], EE[m], ME[m], VX[m], VY[m], VZ[m], WIX[m], WIY[m],
                                            WIZ[m], WJX[m], WJY[m], WJZ[m], history);
    FX[m] = r.fx;
    FY[m] = r.fy;
    FZ[m] = r.fz;
    TIX[m] = r.tix;
    TIY[m] = r.tiy;
    TIZ[m] = r.tiz;
    TJX[m] = r.tjx;
    TJY[m] = r.tjy;
    TJZ[m] = r.tjz;
    const double ratio = g.overlap * IR[m];
    max_ratio = ratio > max_ratio ? ratio : max_ratio;
  }
  return max_ratio;
}

[[gnu::always_inline]] inline double wall_pack_loop(double* data, std::size_t stride, std::size_t count,
                                                    const law::Coefficients& c) {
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
  const law::Coefficients k = c;
  double max_ratio = 0.0;
#pragma omp simd reduction(max : max_ratio)
  for (std::size_t m = 0; m < count; ++m) {
    // The plane is the second body: l_j = 0, ω_j = 0; the sphere's radius is R*.
    const law::Geometry g = law::plane_geometry(NX[m], NY[m], NZ[m], DI[m], RA[m]);
    law::PairHistory history;
    const law::Result r = law::evaluate_law(k, g, RA[m], EF[m], MF[m], VX[m], VY[m], VZ[m], WX[m], WY[m],
                                            WZ[m], 0.0, 0.0, 0.0, history);
    FX[m] = r.fx;
    FY[m] = r.fy;
    FZ[m] = r.fz;
    TX[m] = r.tix;
    TY[m] = r.tiy;
    TZ[m] = r.tiz;
    const double ratio = g.overlap / RA[m];
    max_ratio = ratio > max_ratio ? ratio : max_ratio;
  }
  return max_ratio;
}

double contact_pack_baseline(double* data, std::size_t stride, std::size_t count,
                             const law::Coefficients& c) {
  return contact_pack_loop(data, stride, count, c);
}
double wall_pack_baseline(double* data, std::size_t stride, std::size_t count, const law::Coefficients& c) {
  return wall_pack_loop(data, stride, count, c);
}
#ifdef SLMSIM_DEM_HAVE_AVX2
__attribute__((target("avx2"))) double contact_pack_avx2(double* data, std::size_t stride, std::size_t count,
                                                         const law::Coefficients& c) {
  return contact_pack_loop(data, stride, count, c);
}
__attribute__((target("avx2"))) double wall_pack_avx2(double* data, std::size_t stride, std::size_t count,
                                                      const law::Coefficients& c) {
  return wall_pack_loop(data, stride, count, c);
}
#endif

}  // namespace

bool simd_variant_available(SimdVariant v) {
  if (v == SimdVariant::baseline) return true;
#ifdef SLMSIM_DEM_HAVE_AVX2
  static const bool avx2 = [] {
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx2") != 0;
  }();
  return avx2;
#else
  return false;
#endif
}

SimdVariant best_simd_variant() {
  static const SimdVariant best =
      simd_variant_available(SimdVariant::avx2) ? SimdVariant::avx2 : SimdVariant::baseline;
  return best;
}

double evaluate_contact_pack(SimdVariant v, double* data, std::size_t stride, std::size_t count,
                             const ContactModel::Coefficients& c) {
#ifdef SLMSIM_DEM_HAVE_AVX2
  if (v == SimdVariant::avx2) return contact_pack_avx2(data, stride, count, c);
#endif
  require(v == SimdVariant::baseline, "contact kernel: SIMD variant not compiled");
  return contact_pack_baseline(data, stride, count, c);
}

double evaluate_contact_pack(double* data, std::size_t stride, std::size_t count,
                             const ContactModel::Coefficients& c) {
  return evaluate_contact_pack(best_simd_variant(), data, stride, count, c);
}

double evaluate_wall_pack(SimdVariant v, double* data, std::size_t stride, std::size_t count,
                          const ContactModel::Coefficients& c) {
#ifdef SLMSIM_DEM_HAVE_AVX2
  if (v == SimdVariant::avx2) return wall_pack_avx2(data, stride, count, c);
#endif
  require(v == SimdVariant::baseline, "wall kernel: SIMD variant not compiled");
  return wall_pack_baseline(data, stride, count, c);
}

double evaluate_wall_pack(double* data, std::size_t stride, std::size_t count,
                          const ContactModel::Coefficients& c) {
  return evaluate_wall_pack(best_simd_variant(), data, stride, count, c);
}

}  // namespace slmsim::dem
