// Parts of the thermal DEM apart from the step (thermal.cpp): names, parameter checks, phase
// counts, the exposed top layer and the temperature-dependent compliance.
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <iterator>
#include <limits>

#include "slmsim/core/enum_names.hpp"
#include "slmsim/core/error.hpp"
#include "slmsim/dem/thermal.hpp"

namespace slmsim::dem {

const char* conductance_law_name(ConductanceLaw law) {
  return enum_name(law, std::array{"thesis", "batchelor_obrien", "liggghts"});
}

const char* contact_radius_model_name(ContactRadiusModel model) {
  return enum_name(model, std::array{"intersection", "hertz"});
}

const char* thermal_integrator_name(ThermalIntegrator integrator) {
  return enum_name(integrator, std::array{"trapezoidal", "explicit_euler"});
}

void ThermalParameters::validate() const {
  require(std::isfinite(tolerance) && tolerance > 0.0,
          "thermal: tolerance (K) of the trapezoidal iteration must be a positive number");
  require(max_iterations >= 1, "thermal: max_iterations must be at least 1");
  require(std::isfinite(stability_limit) && stability_limit > 0.0 && stability_limit <= 1.0,
          "thermal: stability_limit must lie in (0, 1]");
  require(std::isfinite(neighbour_skin) && neighbour_skin >= 0.0,
          "thermal: neighbour_skin must not be negative");
  require(std::isfinite(surface.convection_coefficient) && surface.convection_coefficient >= 0.0,
          "thermal: surface convection_coefficient must not be negative");
  require(std::isfinite(surface.emissivity) && surface.emissivity >= 0.0 && surface.emissivity <= 1.0,
          "thermal: surface emissivity must lie in [0, 1]");
  require(std::isfinite(surface.ambient_temperature) && surface.ambient_temperature >= 0.0,
          "thermal: surface ambient_temperature must be a non-negative temperature in K");
  require(std::isfinite(gas.pressure) && gas.pressure > 0.0, "thermal: gas pressure (Pa) must be positive");
  require(std::isfinite(gas.accommodation) && gas.accommodation > 0.0 && gas.accommodation <= 1.0,
          "thermal: gas accommodation coefficient must lie in (0, 1]");
  require(std::isfinite(gas.envelope) && gas.envelope > 0.0 && gas.envelope <= 1.0,
          "thermal: gas envelope (relative fluid-layer thickness) must lie in (0, 1]");
  for (const auto& pl : plates) {
    require(std::isfinite(pl.height), "thermal: plate height must be finite (m)");
    require(std::isfinite(pl.temperature) && pl.temperature > 0.0,
            "thermal: plate temperature must be positive (K)");
    require(std::isfinite(pl.conductivity) && pl.conductivity > 0.0,
            "thermal: plate conductivity must be positive (W/(m K))");
    require(!pl.conducting || pl.above,
            "thermal: a conducting plate must lie under the particles (above = true)");
  }
  require(
      std::count_if(plates.begin(), plates.end(), [](const ThermalPlate& p) { return p.conducting; }) <= 1,
      "thermal: at most one plate conducts");
}

const char* loss_area_name(LossArea a) { return enum_name(a, std::array{"top_projection", "sphere"}); }

const char* gas_kind_name(GasKind g) { return enum_name(g, std::array{"argon", "nitrogen"}); }

PhaseCounts ThermalModel::phase_counts(const Particles& p) const {
  PhaseCounts c;
  std::size_t* count[] = {&c.solid, &c.melting, &c.liquid, &c.evaporating, &c.vapour};  // by material::Phase
  for (std::uint8_t s : p.state)
    if (s < std::size(count)) ++*count[s];
  return c;
}

std::vector<std::uint8_t> top_layer(const Particles& p) {
  const std::size_t n = p.size();
  std::vector<std::uint8_t> exposed(n, 1);
  if (n == 0) return exposed;
  double xlo = std::numeric_limits<double>::max(), ylo = xlo;
  double xhi = std::numeric_limits<double>::lowest(), yhi = xhi, rmax = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    xlo = std::min(xlo, p.position[i].x);
    xhi = std::max(xhi, p.position[i].x);
    ylo = std::min(ylo, p.position[i].y);
    yhi = std::max(yhi, p.position[i].y);
    rmax = std::max(rmax, p.radius[i]);
  }
  double cell = std::max(rmax, 1e-300);
  auto dims = [&](double h, double lo, double hi) { return static_cast<long long>((hi - lo) / h) + 1; };
  while (dims(cell, xlo, xhi) * dims(cell, ylo, yhi) > 4 * static_cast<long long>(n) + 16) cell *= 1.5;
  const long long nx = dims(cell, xlo, xhi), ny = dims(cell, ylo, yhi);
  std::vector<std::int32_t> start(static_cast<std::size_t>(nx * ny) + 1, 0), items(n), column(n);
  for (std::size_t i = 0; i < n; ++i) {
    const long long cx = std::min(nx - 1, static_cast<long long>((p.position[i].x - xlo) / cell));
    const long long cy = std::min(ny - 1, static_cast<long long>((p.position[i].y - ylo) / cell));
    column[i] = static_cast<std::int32_t>(cy * nx + cx);
    ++start[static_cast<std::size_t>(column[i]) + 1];
  }
  for (std::size_t c = 0; c + 1 < start.size(); ++c) start[c + 1] += start[c];
  {
    std::vector<std::int32_t> fill(start.begin(), start.end() - 1);
    for (std::size_t i = 0; i < n; ++i)
      items[static_cast<std::size_t>(fill[static_cast<std::size_t>(column[i])]++)] =
          static_cast<std::int32_t>(i);
  }
  // A sphere j blocks i if the vertical ray up from i's top point (x_i, y_i, z_i + r_i) meets it.
  // Columns of width ≥ r_max: a blocking sphere's centre lies within r_j ≤ r_max horizontally.
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 xi = p.position[i];
    const double top = xi.z + p.radius[i];
    const long long cx = column[i] % nx, cy = column[i] / nx;
    bool blocked = false;
    for (long long dy = -1; dy <= 1 && !blocked; ++dy)
      for (long long dx = -1; dx <= 1 && !blocked; ++dx) {
        const long long x = cx + dx, y = cy + dy;
        if (x < 0 || y < 0 || x >= nx || y >= ny) continue;
        const auto c = static_cast<std::size_t>(y * nx + x);
        for (std::int32_t e = start[c]; e < start[c + 1]; ++e) {
          const auto j = static_cast<std::size_t>(items[static_cast<std::size_t>(e)]);
          if (j == i) continue;
          const double rx = p.position[j].x - xi.x, ry = p.position[j].y - xi.y;
          const double rho2 = rx * rx + ry * ry, rj2 = p.radius[j] * p.radius[j];
          if (rho2 >= rj2) continue;
          if (p.position[j].z + std::sqrt(rj2 - rho2) > top) {
            blocked = true;
            break;
          }
        }
      }
    exposed[i] = blocked ? 0 : 1;
  }
  return exposed;
}

void update_compliance_from_temperature(Particles& p, std::span<const material::Material> materials) {
  const std::size_t n = p.size();
  require(p.compliance.size() == n && p.temperature.size() == n && p.material.size() == n,
          "update_compliance_from_temperature: particle fields have inconsistent sizes");
  for (std::size_t i = 0; i < n; ++i)
    if (p.material[i] < 0 || static_cast<std::size_t>(p.material[i]) >= materials.size())
      throw Error("update_compliance_from_temperature: a particle's material index is out of range");
  int bad = 0;
#pragma omp parallel for schedule(static) reduction(| : bad)
  for (std::size_t i = 0; i < n; ++i) {
    const auto& m = materials[static_cast<std::size_t>(p.material[i])];
    const double e = m.youngs_modulus(p.temperature[i]);
    if (!(e > 0.0)) {
      bad = 1;
      continue;
    }
    p.compliance[i] = (1.0 - m.poisson_ratio * m.poisson_ratio) / e;
  }
  require(bad == 0,
          "update_compliance_from_temperature: the Young's modulus table gives a non-positive value");
}

}  // namespace slmsim::dem
