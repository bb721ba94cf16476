#include "slmsim/material/table.hpp"

#include <algorithm>
#include <cmath>

#include "slmsim/core/error.hpp"

namespace slmsim::material {

Table::Table(double constant) : x_{0.0}, y_{constant}, cumulative_{0.0} {}

Table::Table(std::vector<double> x, std::vector<double> y, const std::string& what)
    : x_(std::move(x)), y_(std::move(y)) {
  require(!x_.empty() && x_.size() == y_.size(),
          what + ": a table needs the same number (at least one) of temperatures and values");
  for (std::size_t i = 0; i < x_.size(); ++i) {
    require(std::isfinite(x_[i]) && std::isfinite(y_[i]), what + ": table entries must be finite numbers");
    if (i > 0) require(x_[i] > x_[i - 1], what + ": table temperatures must be strictly increasing");
  }
  cumulative_.assign(x_.size(), 0.0);
  for (std::size_t i = 1; i < x_.size(); ++i)
    cumulative_[i] = cumulative_[i - 1] + 0.5 * (y_[i] + y_[i - 1]) * (x_[i] - x_[i - 1]);
}

double Table::operator()(double x) const {
  if (x <= x_.front()) return y_.front();
  if (x >= x_.back()) return y_.back();
  const auto it = std::upper_bound(x_.begin(), x_.end(), x);
  const std::size_t i = static_cast<std::size_t>(it - x_.begin());
  const double w = (x - x_[i - 1]) / (x_[i] - x_[i - 1]);
  return y_[i - 1] + w * (y_[i] - y_[i - 1]);
}

double Table::antiderivative(double x) const {
  if (x <= x_.front()) return y_.front() * (x - x_.front());
  if (x >= x_.back()) return cumulative_.back() + y_.back() * (x - x_.back());
  const auto it = std::upper_bound(x_.begin(), x_.end(), x);
  const std::size_t i = static_cast<std::size_t>(it - x_.begin());
  return cumulative_[i - 1] + 0.5 * ((*this)(x) + y_[i - 1]) * (x - x_[i - 1]);
}

double Table::integral(double a, double b) const { return antiderivative(b) - antiderivative(a); }

}  // namespace slmsim::material
