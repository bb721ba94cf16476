#include "slmsim/dem/substrate.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "slmsim/core/error.hpp"

namespace slmsim::dem {

void SubstrateParameters::validate() const {
  const auto fail = [](const char* field, const std::string& what) {
    throw Error(fmt::format("substrate: {} {}", field, what));
  };
  if (!(x1 > x0)) fail("x1", fmt::format("({:g} m) must exceed x0 ({:g} m)", x1, x0));
  if (!(y1 > y0)) fail("y1", fmt::format("({:g} m) must exceed y0 ({:g} m)", y1, y0));
  if (!(depth > 0.0)) fail("depth", "must be positive (m)");
  if (!(cell > 0.0)) fail("cell", "must be positive (m)");
  if (!(conductivity > 0.0)) fail("conductivity", "must be positive (W/(m K))");
  if (!(density > 0.0)) fail("density", "must be positive (kg/m³)");
  if (!(specific_heat > 0.0)) fail("specific_heat", "must be positive (J/(kg K))");
  if (!(initial_temperature > 0.0)) fail("initial_temperature", "must be positive (K)");
  if (!(bottom_temperature > 0.0)) fail("bottom_temperature", "must be positive (K)");
  if (!(stability_fraction > 0.0 && stability_fraction <= 1.0))
    fail("stability_fraction", "must be in (0, 1]");
  const double cells = std::ceil((x1 - x0) / cell) * std::ceil((y1 - y0) / cell) * std::ceil(depth / cell);
  if (cells > 5e7)
    fail("cell", fmt::format("gives {:.3g} cells (at most 5e7): make the cells larger", cells));
}

namespace {
std::size_t cells_along(double length, double cell) {
  return static_cast<std::size_t>(std::max(1.0, std::round(length / cell)));
}
}  // namespace

ConductingSubstrate::ConductingSubstrate(const SubstrateParameters& p) : p_(p) {
  p_.validate();
  nx_ = cells_along(p_.x1 - p_.x0, p_.cell);
  ny_ = cells_along(p_.y1 - p_.y0, p_.cell);
  nz_ = cells_along(p_.depth, p_.cell);
  dx_ = (p_.x1 - p_.x0) / static_cast<double>(nx_);
  dy_ = (p_.y1 - p_.y0) / static_cast<double>(ny_);
  dz_ = p_.depth / static_cast<double>(nz_);
  capacity_ = p_.density * p_.specific_heat * dx_ * dy_ * dz_;  // J/K per cell
  const double k = p_.conductivity;
  const double gx = k * dy_ * dz_ / dx_, gy = k * dx_ * dz_ / dy_, gz = k * dx_ * dy_ / dz_;
  // Largest row sum: two faces per direction, a held bottom face (half a cell, 2 gz) in place of one.
  const double row = 2.0 * gx + 2.0 * gy + (p_.bottom_held ? 3.0 : 2.0) * gz;
  stable_ = capacity_ / row;
  t_.assign(nx_ * ny_ * nz_, p_.initial_temperature);
  next_.assign(t_.size(), 0.0);
  pending_.assign(t_.size(), 0.0);
}

std::size_t ConductingSubstrate::top_cell(double x, double y) const {
  const auto along = [](double v, double lo, double d, std::size_t n) {
    const double s = std::floor((v - lo) / d);
    if (!(s > 0.0)) return std::size_t{0};  // (NaN too)
    return std::min(static_cast<std::size_t>(s), n - 1);
  };
  return index(along(x, p_.x0, dx_, nx_), along(y, p_.y0, dy_, ny_), 0);
}

void ConductingSubstrate::centre(std::size_t c, double& x, double& y, double& z) const {
  const std::size_t i = c % nx_, j = (c / nx_) % ny_, k = c / (nx_ * ny_);
  x = p_.x0 + (static_cast<double>(i) + 0.5) * dx_;
  y = p_.y0 + (static_cast<double>(j) + 0.5) * dy_;
  z = p_.top - (static_cast<double>(k) + 0.5) * dz_;
}

void ConductingSubstrate::deposit(std::size_t c, double joules) {
  require(c < pending_.size(), "ConductingSubstrate::deposit: cell index out of range");
  pending_[c] += joules;
}

int ConductingSubstrate::step(double dt) {
  require(dt > 0.0 && std::isfinite(dt), "ConductingSubstrate::step: the step must be positive");
  const int n = static_cast<int>(std::ceil(dt / (p_.stability_fraction * stable_)));
  const double h = dt / n, share = 1.0 / n;
  const double k = p_.conductivity;
  const double gx = k * dy_ * dz_ / dx_, gy = k * dx_ * dz_ / dy_, gz = k * dx_ * dy_ / dz_;
  const double gb = 2.0 * gz;  // cell centre to the held bottom face
  for (std::size_t c = 0; c < t_.size(); ++c) ledger_.deposited += pending_[c];
  for (int s = 0; s < n; ++s) {
    double bottom = 0.0;
    for (std::size_t kk = 0; kk < nz_; ++kk)
      for (std::size_t j = 0; j < ny_; ++j)
        for (std::size_t i = 0; i < nx_; ++i) {
          const std::size_t c = index(i, j, kk);
          const double t = t_[c];
          double q = pending_[c] * share / h;  // W
          if (i > 0) q += gx * (t_[c - 1] - t);
          if (i + 1 < nx_) q += gx * (t_[c + 1] - t);
          if (j > 0) q += gy * (t_[c - nx_] - t);
          if (j + 1 < ny_) q += gy * (t_[c + nx_] - t);
          if (kk > 0) q += gz * (t_[c - nx_ * ny_] - t);
          if (kk + 1 < nz_) {
            q += gz * (t_[c + nx_ * ny_] - t);
          } else if (p_.bottom_held) {
            const double qb = gb * (p_.bottom_temperature - t);
            q += qb;
            bottom += qb * h;
          }
          next_[c] = t + h * q / capacity_;
        }
    t_.swap(next_);
    ledger_.bottom += bottom;
  }
  std::fill(pending_.begin(), pending_.end(), 0.0);
  double stored = 0.0;
  for (const double t : t_) stored += capacity_ * (t - p_.initial_temperature);
  ledger_.stored = stored;
  return n;
}

void ConductingSubstrate::serialize(BinaryWriter& w) const {
  w.put<std::uint64_t>(t_.size());
  w.put_vector(t_);
  w.put(ledger_);
}

void ConductingSubstrate::restore(BinaryReader& r) {
  if (r.get<std::uint64_t>() != t_.size())
    throw Error("substrate checkpoint: the grid differs from the scenario's (cell count)");
  auto t = r.get_vector<double>();
  if (t.size() != t_.size()) throw Error("substrate checkpoint: truncated or corrupt temperatures");
  t_ = std::move(t);
  ledger_ = r.get<SubstrateLedger>();
  std::fill(pending_.begin(), pending_.end(), 0.0);
}

}  // namespace slmsim::dem
