#include "slmsim/scenarios/plate_track/pool.hpp"

#include <algorithm>
#include <cmath>

namespace slmsim::scenarios {

namespace {

// Samples 0 = inset, then k·d up to `extent − inset`.
std::vector<double> axis_samples(double extent, double d, double inset) {
  std::vector<double> s{inset};
  for (double v = d; v < extent - inset; v += d) s.push_back(v);
  s.push_back(extent - inset);
  return s;
}

// Along samples f[offset + k·stride] (positions s[k]) from k0 (f ≥ tm) in direction dir: the
// linearly interpolated position where f falls below tm (the last sample if it never does).
double crossing(const std::vector<double>& f, const std::vector<double>& s, std::size_t k0, int dir,
                double tm, std::size_t stride, std::size_t offset) {
  const auto at = [&](std::size_t k) { return f[offset + k * stride]; };
  std::size_t k = k0;
  while (true) {
    const std::ptrdiff_t next = static_cast<std::ptrdiff_t>(k) + dir;
    if (next < 0 || next >= static_cast<std::ptrdiff_t>(s.size())) return s[k];
    const auto n = static_cast<std::size_t>(next);
    if (at(n) < tm) {
      const double w = (at(k) - tm) / (at(k) - at(n));
      return s[k] + w * (s[n] - s[k]);
    }
    k = n;
  }
}

// Largest of v over columns, refined by the parabola through the best one and its neighbours.
std::pair<double, double> refined_max(const std::vector<double>& v, const std::vector<double>& x) {
  std::size_t b = 0;
  for (std::size_t i = 1; i < v.size(); ++i)
    if (v[i] > v[b]) b = i;
  if (b == 0 || b + 1 >= v.size() || v[b - 1] <= 0.0 || v[b + 1] <= 0.0) return {x[b], v[b]};
  const double a = v[b - 1], c = v[b + 1], m = v[b];
  const double curv = a - 2.0 * m + c;
  if (!(curv < 0.0)) return {x[b], m};
  const double t = 0.5 * (a - c) / curv;  // offset in columns, |t| ≤ 1/2
  const double dx = 0.5 * (x[b + 1] - x[b - 1]);
  return {x[b] + t * dx, m - 0.25 * (a - c) * t};
}

}  // namespace

PoolProbes::PoolProbes(double length, double half_width, double depth, double spacing, double inset,
                       const std::vector<Vec3>& nodes, double h, const otm::LmeParameters& lme) {
  xs_ = axis_samples(length, spacing, inset);
  ys_ = axis_samples(half_width, spacing, inset);
  zs_ = axis_samples(depth, spacing, inset);
  nx_ = xs_.size();
  ny_ = ys_.size();
  nz_ = zs_.size();
  for (std::size_t j = 0; j < ny_; ++j)
    for (std::size_t i = 0; i < nx_; ++i) top_.push_back({xs_[i], ys_[j], -inset});
  for (std::size_t k = 0; k < nz_; ++k)
    for (std::size_t i = 0; i < nx_; ++i) side_.push_back({xs_[i], inset, -zs_[k]});
  sf_top_ = otm::build_shape_functions(top_, nodes, h, lme);
  sf_side_ = otm::build_shape_functions(side_, nodes, h, lme);
}

PoolSize PoolProbes::measure(const std::vector<double>& theta, double tm) {
  t_top_.resize(top_.size());
  t_side_.resize(side_.size());
  for (std::size_t q = 0; q < top_.size(); ++q) t_top_[q] = sf_top_.interpolate(q, theta);
  for (std::size_t q = 0; q < side_.size(); ++q) t_side_[q] = sf_side_.interpolate(q, theta);
  // The hottest probe on the axis (row j = 0 of the top grid).
  std::size_t peak = 0;
  for (std::size_t i = 1; i < nx_; ++i)
    if (t_top_[i] > t_top_[peak]) peak = i;
  if (t_top_[peak] < tm) return {};
  // Half width per column (top grid, stride nx along y) and depth per column (side grid).
  std::vector<double> hw(nx_, 0.0), dp(nx_, 0.0);
  for (std::size_t i = 0; i < nx_; ++i) {
    if (t_top_[i] >= tm) hw[i] = crossing(t_top_, ys_, 0, +1, tm, nx_, i);
    if (t_side_[i] >= tm) dp[i] = crossing(t_side_, zs_, 0, +1, tm, nx_, i);
  }
  return analytic::pool_extent(crossing(t_top_, xs_, peak, +1, tm, 1, 0),
                               crossing(t_top_, xs_, peak, -1, tm, 1, 0), refined_max(hw, xs_),
                               refined_max(dp, xs_));
}

}  // namespace slmsim::scenarios
