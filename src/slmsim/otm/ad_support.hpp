#pragma once
// Internal to otm/ (mechanics.cpp, surface_fluxes.cpp): the forward-mode automatic-differentiation
// scalar over the 13 local variables of a point and the 3×3 algebra written for any scalar type S
// (double or AD), so one template gives both the value and its exact tangent.

#include <unsupported/Eigen/AutoDiff>

#include "slmsim/otm/mechanics.hpp"

namespace slmsim::otm::ad {

using AD = Eigen::AutoDiffScalar<LocalVector>;

template <class S>
using M3 = Eigen::Matrix<S, 3, 3>;
template <class S>
using V3 = Eigen::Matrix<S, 3, 1>;

inline double value_of(double x) { return x; }
inline double value_of(const AD& x) { return x.value(); }

/// The 13 local variables as AD seeds: value z_i, derivative e_i.
inline Eigen::Matrix<AD, 13, 1> seeded(const LocalVector& z) {
  Eigen::Matrix<AD, 13, 1> za;
  for (int i = 0; i < 13; ++i) za(i) = AD(z(i), 13, i);
  return za;
}

/// The values of an AD result into v and its derivatives, one row per entry, into D (a zero row
/// where the entry does not depend on the seeds).
template <int N, class Values, class Jacobian>
void split(const Eigen::Matrix<AD, N, 1>& a, Values& v, Jacobian& D) {
  for (int i = 0; i < N; ++i) {
    v(i) = a(i).value();
    if (a(i).derivatives().size() == 13)
      D.row(i) = a(i).derivatives().transpose();
    else
      D.row(i).setZero();
  }
}

/// f(Θ) as a scalar of type S from its value and slope at Θ (exact first-order jet).
template <class S>
S lift(const S& theta, double value, double slope) {
  return S(value) + S(slope) * (theta - S(value_of(theta)));
}

/// det a, by cofactors along the first row.
template <class S>
S det3(const M3<S>& a) {
  return a(0, 0) * (a(1, 1) * a(2, 2) - a(1, 2) * a(2, 1)) -
         a(0, 1) * (a(1, 0) * a(2, 2) - a(1, 2) * a(2, 0)) +
         a(0, 2) * (a(1, 0) * a(2, 1) - a(1, 1) * a(2, 0));
}

/// a⁻¹ = adj(a)/det, with det = det3(a) given.
template <class S>
M3<S> inv3(const M3<S>& a, const S& det) {
  M3<S> c;
  c(0, 0) = a(1, 1) * a(2, 2) - a(1, 2) * a(2, 1);
  c(0, 1) = a(0, 2) * a(2, 1) - a(0, 1) * a(2, 2);
  c(0, 2) = a(0, 1) * a(1, 2) - a(0, 2) * a(1, 1);
  c(1, 0) = a(1, 2) * a(2, 0) - a(1, 0) * a(2, 2);
  c(1, 1) = a(0, 0) * a(2, 2) - a(0, 2) * a(2, 0);
  c(1, 2) = a(0, 2) * a(1, 0) - a(0, 0) * a(1, 2);
  c(2, 0) = a(1, 0) * a(2, 1) - a(1, 1) * a(2, 0);
  c(2, 1) = a(0, 1) * a(2, 0) - a(0, 0) * a(2, 1);
  c(2, 2) = a(0, 0) * a(1, 1) - a(0, 1) * a(1, 0);
  const S inv_det = S(1.0) / det;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) c(i, j) *= inv_det;
  return c;
}

/// a⁻ᵀ (the cofactor matrix over det), and det = det3(a).
template <class S>
M3<S> inverse_transpose(const M3<S>& a, S& det) {
  det = det3<S>(a);
  return inv3<S>(a, det).transpose();
}

}  // namespace slmsim::otm::ad
