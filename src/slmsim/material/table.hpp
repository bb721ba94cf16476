#pragma once
// Piecewise-linear property tables y(T) (thesis §1.3: "by means of substance tables,
// the most material data can be linearized conditional on their temperature").
// Values are held constant outside the tabulated range.
#include <string>
#include <vector>

namespace slmsim::material {

class Table {
 public:
  Table() = default;
  /// A constant property.
  explicit Table(double constant);
  /// Breakpoints must be strictly increasing in x; throws slmsim::Error otherwise.
  Table(std::vector<double> x, std::vector<double> y, const std::string& what = "table");

  double operator()(double x) const;
  /// Exact integral of the piecewise-linear function over [a, b] (a may exceed b).
  double integral(double a, double b) const;
  const std::vector<double>& x() const { return x_; }
  const std::vector<double>& y() const { return y_; }
  bool is_constant() const { return x_.size() == 1; }

 private:
  double antiderivative(double x) const;  // integral from x_.front()
  std::vector<double> x_{0.0};
  std::vector<double> y_{0.0};
  std::vector<double> cumulative_{0.0};
};

}  // namespace slmsim::material
