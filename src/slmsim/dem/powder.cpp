#include "slmsim/dem/powder.hpp"

#include <cmath>

#include "slmsim/core/constants.hpp"
#include "slmsim/core/error.hpp"
#include "slmsim/core/rng.hpp"

namespace slmsim::dem {

namespace {
// Standard normal quantile z_0.9 = 1.2815515655446004.
constexpr double z90 = 1.2815515655446004;

double standard_normal(RandomStream& s) {
  // Box–Muller; u1 in (0, 1].
  const double u1 = 1.0 - s.uniform();
  const double u2 = s.uniform();
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * constants::pi * u2);
}
}  // namespace

RadiusDistribution lognormal_from_quantiles(double d10, double d50, double d90, double r_min, double r_max) {
  require(d10 > 0 && d10 < d50 && d50 < d90, "powder: need 0 < D10 < D50 < D90");
  RadiusDistribution d;
  d.kind = RadiusDistributionKind::lognormal;
  const double mu = std::log(d50 / 2.0);
  const double s = std::log(d90 / d10) / (2.0 * z90);
  // Store as mean and standard deviation of r.
  d.mean = std::exp(mu + 0.5 * s * s);
  d.sigma = d.mean * std::sqrt(std::exp(s * s) - 1.0);
  d.r_min = r_min;
  d.r_max = r_max;
  return d;
}

std::vector<double> sample_radii(const RadiusDistribution& d, std::size_t n, std::uint64_t seed) {
  require(d.r_min > 0.0, "powder: r_min must be positive");
  require(d.r_max >= d.r_min, "powder: r_min must not exceed r_max");
  std::vector<double> r(n);
  for (std::size_t i = 0; i < n; ++i) {
    RandomStream s(seed, RngPurpose::radius, i);
    double value = 0.0;
    for (int attempt = 0;; ++attempt) {
      require(attempt < 100000, "powder: the truncation [r_min, r_max] lies far outside the distribution");
      switch (d.kind) {
        case RadiusDistributionKind::uniform:
          value = s.uniform(d.r_min, d.r_max);
          break;
        case RadiusDistributionKind::normal:
          value = d.mean + d.sigma * standard_normal(s);
          break;
        case RadiusDistributionKind::lognormal: {
          const double s2 = std::log(1.0 + (d.sigma * d.sigma) / (d.mean * d.mean));
          const double mu = std::log(d.mean) - 0.5 * s2;
          value = std::exp(mu + std::sqrt(s2) * standard_normal(s));
          break;
        }
      }
      if (value >= d.r_min && value <= d.r_max) break;
    }
    r[i] = value;
  }
  return r;
}

namespace {
struct LatticeShape {
  long long nx, ny, nz;
  double spacing;
};
LatticeShape lattice_shape(const LatticeFill& f, double r_max) {
  const double s = 2.0 * r_max * (1.0 + f.gap);
  const Vec3 size = f.hi - f.lo;
  LatticeShape shape{static_cast<long long>(size.x / s), static_cast<long long>(size.y / s),
                     static_cast<long long>((size.z - f.bottom) / s), s};
  if (shape.nz < 0) shape.nz = 0;
  return shape;
}
}  // namespace

std::size_t lattice_capacity(const LatticeFill& f, double r_max) {
  const auto s = lattice_shape(f, r_max);
  return static_cast<std::size_t>(s.nx * s.ny * s.nz);
}

std::vector<Vec3> lattice_positions(const LatticeFill& f, double r_max, std::size_t n, std::uint64_t seed) {
  require(f.gap >= 0.0 && f.jitter >= 0.0 && f.jitter <= 1.0, "powder: need gap ≥ 0 and jitter in [0, 1]");
  const auto shape = lattice_shape(f, r_max);
  const std::size_t capacity = static_cast<std::size_t>(shape.nx * shape.ny * shape.nz);
  if (n > capacity)
    throw Error("powder: " + std::to_string(n) +
                " particles do not fit into the container: its lattice holds " + std::to_string(capacity) +
                " (" + std::to_string(shape.nx) + " x " + std::to_string(shape.ny) + " x " +
                std::to_string(shape.nz) +
                "); make the container taller (container.size) or use fewer particles (powder.count)");
  const Vec3 size = f.hi - f.lo;
  // Centre the lattice horizontally.
  const double x0 =
      f.lo.x + 0.5 * (size.x - static_cast<double>(shape.nx) * shape.spacing) + 0.5 * shape.spacing;
  const double y0 =
      f.lo.y + 0.5 * (size.y - static_cast<double>(shape.ny) * shape.spacing) + 0.5 * shape.spacing;
  const double z0 = f.lo.z + f.bottom + 0.5 * shape.spacing;
  const double amplitude = f.jitter * f.gap * r_max;
  std::vector<Vec3> x(n);
  for (std::size_t k = 0; k < n; ++k) {
    const long long ix = static_cast<long long>(k) % shape.nx;
    const long long iy = (static_cast<long long>(k) / shape.nx) % shape.ny;
    const long long iz = static_cast<long long>(k) / (shape.nx * shape.ny);
    RandomStream s(seed, RngPurpose::placement, k);
    x[k] = {x0 + static_cast<double>(ix) * shape.spacing + amplitude * (2.0 * s.uniform() - 1.0),
            y0 + static_cast<double>(iy) * shape.spacing + amplitude * (2.0 * s.uniform() - 1.0),
            z0 + static_cast<double>(iz) * shape.spacing + amplitude * (2.0 * s.uniform() - 1.0)};
  }
  return x;
}

std::vector<Vec3> wall_particle_positions(const Vec3& lo, const Vec3& hi, double r) {
  require(r > 0.0, "walls: wall particle radius must be positive");
  std::vector<Vec3> out;
  const double s = 2.0 * r;
  const auto count = [&](double length) { return static_cast<long long>(std::ceil(length / s)) + 1; };
  const Vec3 size = hi - lo;
  const long long nx = count(size.x), ny = count(size.y), nz = count(size.z);
  const auto coord = [&](double start, double length, long long k, long long total) {
    return total > 1 ? start + length * static_cast<double>(k) / static_cast<double>(total - 1) : start;
  };
  // Floor at z = lo.z − r.
  for (long long iy = 0; iy < ny; ++iy)
    for (long long ix = 0; ix < nx; ++ix)
      out.emplace_back(coord(lo.x, size.x, ix, nx), coord(lo.y, size.y, iy, ny), lo.z - r);
  // Side walls (x = lo−r, hi+r; y = lo−r, hi+r).
  for (long long iz = 0; iz < nz; ++iz) {
    const double z = coord(lo.z + r, size.z - r, iz, nz);
    for (long long iy = 0; iy < ny; ++iy) {
      out.emplace_back(lo.x - r, coord(lo.y, size.y, iy, ny), z);
      out.emplace_back(hi.x + r, coord(lo.y, size.y, iy, ny), z);
    }
    for (long long ix = 0; ix < nx; ++ix) {
      out.emplace_back(coord(lo.x, size.x, ix, nx), lo.y - r, z);
      out.emplace_back(coord(lo.x, size.x, ix, nx), hi.y + r, z);
    }
  }
  return out;
}

}  // namespace slmsim::dem
