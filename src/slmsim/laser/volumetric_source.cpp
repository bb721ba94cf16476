#include "slmsim/laser/volumetric_source.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "slmsim/core/constants.hpp"
#include "slmsim/core/error.hpp"

namespace slmsim::laser {

namespace {
constexpr double neg_inf = -std::numeric_limits<double>::infinity();
}

double extinction_coefficient(double porosity, double length) {
  require(porosity > 0.0 && porosity < 1.0, "porosity must lie in (0, 1)");
  require(length > 0.0 && std::isfinite(length), "extinction length D must be > 0");
  return 3.0 * (1.0 - porosity) / (2.0 * porosity * length);  // eq. 8
}

double depth_density(double depth, double beta, double penetration_depth) {
  if (!(depth >= 0.0 && depth <= penetration_depth)) return 0.0;
  // eq. 7; expm1 keeps the normalisation accurate for small βD.
  return beta * std::exp(-beta * depth) / (-std::expm1(-beta * penetration_depth));
}

SurfaceHeight SurfaceHeight::plane(double height) {
  require(std::isfinite(height), "surface plane height must be finite");
  SurfaceHeight s;
  s.plane_height_ = height;
  return s;
}

SurfaceHeight SurfaceHeight::from_absorbers(const AbsorberView& absorbers, double cell_size) {
  absorbers.validate();
  require(absorbers.size() > 0, "surface height: no absorbers");
  if (cell_size <= 0.0) {
    double sum = 0.0;
    for (double r : absorbers.radii) sum += r;
    cell_size = sum / static_cast<double>(absorbers.size());
  }
  const Box b = absorbers.bounds();
  SurfaceHeight s;
  s.cell_ = cell_size;
  s.x0_ = b.lo.x;
  s.y0_ = b.lo.y;
  const double nxd = std::ceil((b.hi.x - b.lo.x) / cell_size), nyd = std::ceil((b.hi.y - b.lo.y) / cell_size);
  require(nxd * nyd < 2.0e8, "surface height grid too fine: increase the cell size");
  s.nx_ = std::max(1, static_cast<int>(nxd));
  s.ny_ = std::max(1, static_cast<int>(nyd));
  s.heights_.assign(static_cast<std::size_t>(s.nx_) * static_cast<std::size_t>(s.ny_), neg_inf);
  for (std::size_t i = 0; i < absorbers.size(); ++i) {
    const Vec3 c = absorbers.centres[i];
    const double r = absorbers.radii[i];
    const int i0 = std::clamp(static_cast<int>(std::floor((c.x - r - s.x0_) / cell_size)), 0, s.nx_ - 1);
    const int i1 = std::clamp(static_cast<int>(std::floor((c.x + r - s.x0_) / cell_size)), 0, s.nx_ - 1);
    const int j0 = std::clamp(static_cast<int>(std::floor((c.y - r - s.y0_) / cell_size)), 0, s.ny_ - 1);
    const int j1 = std::clamp(static_cast<int>(std::floor((c.y + r - s.y0_) / cell_size)), 0, s.ny_ - 1);
    for (int j = j0; j <= j1; ++j)
      for (int k = i0; k <= i1; ++k) {
        const double xc = s.x0_ + (k + 0.5) * cell_size - c.x, yc = s.y0_ + (j + 0.5) * cell_size - c.y;
        const double rho2 = xc * xc + yc * yc;
        if (rho2 >= r * r) continue;
        double& h = s.heights_[static_cast<std::size_t>(j) * static_cast<std::size_t>(s.nx_) +
                               static_cast<std::size_t>(k)];
        h = std::max(h, c.z + std::sqrt(r * r - rho2));
      }
    const int kc = std::clamp(static_cast<int>(std::floor((c.x - s.x0_) / cell_size)), 0, s.nx_ - 1);
    const int jc = std::clamp(static_cast<int>(std::floor((c.y - s.y0_) / cell_size)), 0, s.ny_ - 1);
    double& h = s.heights_[static_cast<std::size_t>(jc) * static_cast<std::size_t>(s.nx_) +
                           static_cast<std::size_t>(kc)];
    h = std::max(h, c.z + r);
  }
  // Close pin holes: a column no sphere covers at its centre, but with at least 5 of its 8
  // neighbours covered, lies inside the body; give it the highest neighbouring height.
  for (int pass = 0; pass < 2; ++pass) {
    std::vector<double> filled = s.heights_;
    for (int j = 0; j < s.ny_; ++j)
      for (int i = 0; i < s.nx_; ++i) {
        const std::size_t c =
            static_cast<std::size_t>(j) * static_cast<std::size_t>(s.nx_) + static_cast<std::size_t>(i);
        if (std::isfinite(s.heights_[c])) continue;
        int covered = 0;
        double hmax = neg_inf;
        for (int dj = -1; dj <= 1; ++dj)
          for (int di = -1; di <= 1; ++di) {
            const int ii = i + di, jj = j + dj;
            if ((di == 0 && dj == 0) || ii < 0 || jj < 0 || ii >= s.nx_ || jj >= s.ny_) continue;
            const double hn = s.heights_[static_cast<std::size_t>(jj) * static_cast<std::size_t>(s.nx_) +
                                         static_cast<std::size_t>(ii)];
            if (std::isfinite(hn)) {
              ++covered;
              hmax = std::max(hmax, hn);
            }
          }
        if (covered >= 5) filled[c] = hmax;
      }
    s.heights_.swap(filled);
  }
  return s;
}

double SurfaceHeight::at(double x, double y) const {
  if (nx_ == 0) return plane_height_;
  const double fx = (x - x0_) / cell_, fy = (y - y0_) / cell_;
  if (!(fx >= 0.0 && fy >= 0.0 && fx <= nx_ && fy <= ny_)) return neg_inf;
  const int i = std::min(static_cast<int>(fx), nx_ - 1), j = std::min(static_cast<int>(fy), ny_ - 1);
  return heights_[static_cast<std::size_t>(j) * static_cast<std::size_t>(nx_) + static_cast<std::size_t>(i)];
}

bool SurfaceHeight::covered(double x, double y) const { return std::isfinite(at(x, y)); }

VolumetricSource::VolumetricSource(BeerLambertParameters p) : parameters_(p) {
  require(p.absorptivity >= 0.0 && p.absorptivity <= 1.0, "absorptivity must lie in [0, 1]");
  require(p.penetration_depth > 0.0 && std::isfinite(p.penetration_depth), "penetration depth must be > 0 m");
  if (p.extinction_coefficient > 0.0) {
    require(std::isfinite(p.extinction_coefficient), "extinction coefficient must be finite");
    beta_ = p.extinction_coefficient;
  } else {
    beta_ = extinction_coefficient(p.porosity,
                                   p.extinction_length > 0.0 ? p.extinction_length : p.penetration_depth);
  }
}

double VolumetricSource::power_density(const BeamState& beam, double radial_distance, double depth) const {
  return parameters_.absorptivity * beam.power * depth_density(depth, beta_, parameters_.penetration_depth) *
         radial_density(beam.profile, radial_distance, beam.radius);
}

double VolumetricSource::coverage(const BeamState& beam, const SurfaceHeight& surface) {
  if (surface.is_plane()) return 1.0;
  constexpr int rings = 24, sectors = 48;
  Vec3 e1, e2;
  orthonormal_basis(normalized(beam.direction), e1, e2);
  double total = 0.0, covered = 0.0;
  for (int i = 0; i < rings; ++i) {
    const double r = (i + 0.5) / rings * beam.radius;
    const double w = radial_density(beam.profile, r, beam.radius) * r;  // dA ∝ r dr dφ
    for (int j = 0; j < sectors; ++j) {
      const double phi = 2.0 * constants::pi * (j + 0.5) / sectors;
      const Vec3 p = beam.focal_point + e1 * (r * std::cos(phi)) + e2 * (r * std::sin(phi));
      total += w;
      if (surface.covered(p.x, p.y)) covered += w;
    }
  }
  return covered == total ? 1.0 : covered / total;
}

VolumetricDeposit VolumetricSource::evaluate(const BeamState& beam, const AbsorberView& absorbers,
                                             const SurfaceHeight& surface,
                                             std::span<double> power_out) const {
  require(power_out.size() == absorbers.size(),
          "volumetric source: output span size differs from absorber count");
  require(beam.radius > 0.0, "volumetric source: beam radius must be > 0");
  const Vec3 d = normalized(beam.direction);
  require(d.z < -0.999, "volumetric source: depth is measured along z, the beam must point along -z");
  VolumetricDeposit out;
  out.emitted_power = beam.power;
  const double R = beam.radius, R2 = R * R;
  const double alpha_p = parameters_.absorptivity * beam.power;
  double sum = 0.0;
  for (std::size_t i = 0; i < absorbers.size(); ++i) {
    const Vec3 rel = absorbers.centres[i] - beam.focal_point;
    const Vec3 radial = rel - d * dot(rel, d);
    const double r2 = norm2(radial);
    double h = 0.0;
    if (r2 <= R2 && beam.power > 0.0) {
      const Vec3& c = absorbers.centres[i];
      const double zs = surface.at(c.x, c.y);
      const double depth = std::isfinite(zs) ? std::max(0.0, zs - c.z) : 0.0;
      h = power_density(beam, std::sqrt(r2), depth) * absorbers.volume(i);
    }
    power_out[i] = h;
    sum += h;
  }
  out.uncorrected_power = sum;
  out.coverage = coverage(beam, surface);
  out.target_power = alpha_p * out.coverage;
  double f = 1.0;
  if (parameters_.volume_correction) f = sum > 0.0 ? out.target_power / sum : 0.0;
  out.correction_factor = f;
  double deposited = 0.0;
  for (std::size_t i = 0; i < absorbers.size(); ++i) {
    power_out[i] *= f;
    deposited += power_out[i];
    if (power_out[i] > 0.0) ++out.heated_count;
  }
  out.deposited_power = deposited;
  return out;
}

}  // namespace slmsim::laser
