#pragma once
// Batched evaluation of the sphere–sphere contact law (contact.hpp) on packed,
// structure-of-arrays data, so that GCC vectorises it (4 contacts per AVX2 instruction).
// The law is a long dependency chain (4 square roots, 2 divisions) that a scalar loop
// cannot overlap; measured 2-3x faster than the scalar loop. The kernel is compiled for AVX2
// and for baseline x86-64 and chosen at load time; no FMA is used, so both clones and the
// scalar ContactModel::sphere_sphere give bit-identical results (tested).
#include <cstddef>

#include "slmsim/dem/contact.hpp"

namespace slmsim::dem {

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

/// Evaluates contacts [0, count) of the pack; returns the largest overlap / min radius.
double evaluate_contact_pack(double* data, std::size_t stride, std::size_t count,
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
/// ContactModel::sphere_plane (bit-identical); returns the largest overlap / radius.
double evaluate_wall_pack(double* data, std::size_t stride, std::size_t count,
                          const ContactModel::Coefficients& c);

}  // namespace slmsim::dem
