#include "slmsim/dem/contact_kernel.hpp"

#include <cmath>
#include <string>

#include "slmsim/core/error.hpp"
#include "slmsim/dem/contact_law.hpp"

namespace slmsim::dem {

namespace {

// One contact of a pack, s = data + m (its field f is s[f * stride]): the law on its fields, the
// force and torques written back; returns its overlap ratio. One struct per pack layout.
struct SphereSphereLane {
  using P = ContactPack;
  [[gnu::always_inline]] static double evaluate(const law::Coefficients& k, double* s, std::size_t stride) {
    const auto in = [&](int f) { return s[static_cast<std::size_t>(f) * stride]; };
    const law::Geometry g =
        law::sphere_geometry(in(P::dx), in(P::dy), in(P::dz), in(P::radius_sum), in(P::radius_sq_diff));
    law::PairHistory history;
    const law::Result r =
        law::evaluate_law(k, g, in(P::reff), in(P::eeff), in(P::meff), in(P::vx), in(P::vy), in(P::vz),
                          in(P::wix), in(P::wiy), in(P::wiz), in(P::wjx), in(P::wjy), in(P::wjz), history);
    const double ratio = g.overlap * in(P::inv_min_radius);
    put_vec3(s, stride, P::fx, {r.fx, r.fy, r.fz});
    put_vec3(s, stride, P::tix, {r.tix, r.tiy, r.tiz});
    put_vec3(s, stride, P::tjx, {r.tjx, r.tjy, r.tjz});
    return ratio;
  }
};
struct SpherePlaneLane {
  using P = WallPack;
  [[gnu::always_inline]] static double evaluate(const law::Coefficients& k, double* s, std::size_t stride) {
    const auto in = [&](int f) { return s[static_cast<std::size_t>(f) * stride]; };
    // The plane is the second body: l_j = 0, ω_j = 0; the sphere's radius is R*.
    const double radius = in(P::radius);
    const law::Geometry g = law::plane_geometry(in(P::nx), in(P::ny), in(P::nz), in(P::dist), radius);
    law::PairHistory history;
    const law::Result r =
        law::evaluate_law(k, g, radius, in(P::eeff), in(P::meff), in(P::vx), in(P::vy), in(P::vz), in(P::wx),
                          in(P::wy), in(P::wz), 0.0, 0.0, 0.0, history);
    put_vec3(s, stride, P::fx, {r.fx, r.fy, r.fz});
    put_vec3(s, stride, P::tx, {r.tix, r.tiy, r.tiz});
    return g.overlap / radius;
  }
};

// The loop is written once and instantiated per lane and variant by the wrappers below (the law's
// parts are inlined into each, then vectorised with that variant's instructions).
template <class Lane>
[[gnu::always_inline]] inline double pack_loop(double* data, std::size_t stride, std::size_t count,
                                               const law::Coefficients& c) {
  const law::Coefficients k = c;
  double max_ratio = 0.0;
#pragma omp simd reduction(max : max_ratio)
  for (std::size_t m = 0; m < count; ++m) {
    const double ratio = Lane::evaluate(k, data + m, stride);
    max_ratio = ratio > max_ratio ? ratio : max_ratio;
  }
  return max_ratio;
}

template <class Lane>
double pack_baseline(double* data, std::size_t stride, std::size_t count, const law::Coefficients& c) {
  return pack_loop<Lane>(data, stride, count, c);
}
#ifdef SLMSIM_DEM_HAVE_AVX2
template <class Lane>
__attribute__((target("avx2"))) double pack_avx2(double* data, std::size_t stride, std::size_t count,
                                                 const law::Coefficients& c) {
  return pack_loop<Lane>(data, stride, count, c);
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

namespace {
// The variants of one pack kernel: baseline, and AVX2 where compiled (else null).
using PackKernel = double (*)(double*, std::size_t, std::size_t, const law::Coefficients&);
struct PackKernels {
  PackKernel baseline, avx2;
  const char* name;
};
#ifdef SLMSIM_DEM_HAVE_AVX2
constexpr PackKernels kContactKernels{pack_baseline<SphereSphereLane>, pack_avx2<SphereSphereLane>,
                                      "contact kernel"};
constexpr PackKernels kWallKernels{pack_baseline<SpherePlaneLane>, pack_avx2<SpherePlaneLane>, "wall kernel"};
#else
constexpr PackKernels kContactKernels{pack_baseline<SphereSphereLane>, nullptr, "contact kernel"};
constexpr PackKernels kWallKernels{pack_baseline<SpherePlaneLane>, nullptr, "wall kernel"};
#endif

double run_kernel(const PackKernels& k, SimdVariant v, double* data, std::size_t stride, std::size_t count,
                  const ContactModel::Coefficients& c) {
  if (v == SimdVariant::avx2 && k.avx2) return k.avx2(data, stride, count, c);
  require(v == SimdVariant::baseline, std::string(k.name) + ": SIMD variant not compiled");
  return k.baseline(data, stride, count, c);
}
}  // namespace

double evaluate_contact_pack(SimdVariant v, double* data, std::size_t stride, std::size_t count,
                             const ContactModel::Coefficients& c) {
  return run_kernel(kContactKernels, v, data, stride, count, c);
}
double evaluate_wall_pack(SimdVariant v, double* data, std::size_t stride, std::size_t count,
                          const ContactModel::Coefficients& c) {
  return run_kernel(kWallKernels, v, data, stride, count, c);
}

}  // namespace slmsim::dem
