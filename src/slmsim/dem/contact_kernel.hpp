#pragma once
// Batched evaluation of the contact law (contact_law.hpp, the same parts as the scalar
// ContactModel) on packed, structure-of-arrays data, so that GCC vectorises it (4 contacts per
// AVX2 instruction). The law is a long dependency chain (4 square roots, 2 divisions) that a
// scalar loop cannot overlap; measured 2-3x faster than the scalar loop. Each kernel is compiled
// for baseline x86-64 and, where the compiler targets x86-64, for AVX2 (SimdVariant); callers
// pass the variant (best_simd_variant(): the fastest the CPU runs). No FMA is used, so every variant and the
// scalar ContactModel give bit-identical results (tests/unit/test_dem_contact_reference.cpp).
#include <cstddef>

#include "slmsim/dem/contact.hpp"

#if defined(__x86_64__) && !defined(__SANITIZE_ADDRESS__)
#define SLMSIM_DEM_HAVE_AVX2 1
#endif

namespace slmsim::dem {

/// The compiled instruction-set variants of the batched kernels (and of System's pair pipeline).
enum class SimdVariant { baseline, avx2 };
/// Whether `v` was compiled and the CPU runs it.
bool simd_variant_available(SimdVariant v);
/// The fastest available variant (chosen once per process).
SimdVariant best_simd_variant();

/// Field offsets in a packed batch of `stride` contacts: input field f of contact m is
/// data[f * stride + m]; outputs follow the inputs.
struct ContactPack {
  enum Input : int {
    dx,
    dy,
    dz,
    vx,
    vy,
    vz,
    wix,
    wiy,
    wiz,
    wjx,
    wjy,
    wjz,
    radius_sum,
    reff,
    eeff,
    meff,
    radius_sq_diff,
    inv_min_radius,
    input_count
  };
  enum Output : int { fx = input_count, fy, fz, tix, tiy, tiz, tjx, tjy, tjz, field_count };
};

/// Fields f, f + 1, f + 2 of one contact of a pack of `stride` contacts (`s` points at the
/// contact's entry of field 0) as a vector: written, and read.
inline void put_vec3(double* s, std::size_t stride, int f, const Vec3& v) {
  const auto o = static_cast<std::size_t>(f) * stride;
  s[o] = v.x;
  s[o + stride] = v.y;
  s[o + 2 * stride] = v.z;
}
inline Vec3 get_vec3(const double* s, std::size_t stride, int f) {
  const auto o = static_cast<std::size_t>(f) * stride;
  return {s[o], s[o + stride], s[o + 2 * stride]};
}

/// Evaluates contacts [0, count) of the pack with variant `v` (which must be available;
/// best_simd_variant() is the fastest); returns the largest overlap / min radius.
double evaluate_contact_pack(SimdVariant v, double* data, std::size_t stride, std::size_t count,
                             const ContactModel::Coefficients& c);

/// Field offsets in a packed batch of sphere–plane contacts (same layout rule as ContactPack):
/// the plane's unit normal, the centre's distance to the plane, the sphere's radius, the pair's
/// E* = 1/(compliance + wall compliance) and m* = 1/inverse mass (precomputed with the wall
/// candidates), its velocity and angular velocity; outputs force and torque on the sphere.
struct WallPack {
  enum Input : int { nx, ny, nz, dist, radius, eeff, meff, vx, vy, vz, wx, wy, wz, input_count };
  enum Output : int { fx = input_count, fy, fz, tx, ty, tz, field_count };
};

/// Evaluates sphere–plane contacts [0, count) of the pack with the operations of
/// ContactModel::sphere_plane (bit-identical) with variant `v`; returns the largest overlap / radius.
double evaluate_wall_pack(SimdVariant v, double* data, std::size_t stride, std::size_t count,
                          const ContactModel::Coefficients& c);

}  // namespace slmsim::dem
