#include "slmsim/scenarios/laser_dem/settings.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <utility>

#include "slmsim/core/error.hpp"
#include "slmsim/io/beam_checks.hpp"
#include "slmsim/io/read_dem.hpp"
#include "slmsim/io/read_laser.hpp"
#include "slmsim/io/read_material.hpp"
#include "slmsim/io/readers.hpp"
#include "slmsim/io/toml_reader.hpp"

namespace slmsim::io {

namespace {

// [thermal] keys of the gas-phase conduction and the substrate plate (docs/thermal_dem.md).
void read_gas_and_substrate(TomlReader& t, const material::Material& material, dem::ThermalParameters& tp) {
  const std::string gas = t.choice("gas", "none");
  tp.gas.enabled = gas != "none";
  tp.gas.gas = gas == "nitrogen" ? dem::GasKind::nitrogen : dem::GasKind::argon;
  tp.gas.pressure = t.positive("gas_pressure", 101325.0, "Pa");
  tp.gas.accommodation = t.positive("gas_accommodation", 0.8, "α in (0, 1]");
  if (tp.gas.accommodation > 1) t.fail("gas_accommodation", "accepted: α in (0, 1]");
  tp.gas.envelope = t.positive("gas_envelope", 0.4, "δ in (0, 1], fluid envelope / R");
  if (tp.gas.envelope > 1) t.fail("gas_envelope", "accepted: δ in (0, 1]");
  const bool substrate = t.boolean("substrate", false);
  dem::ThermalPlate plate;
  plate.height = t.number("substrate_height", 0.0, "m (the plane the bed lies on)");
  plate.temperature = t.positive("substrate_temperature", 300.0, "K");
  plate.conductivity =
      t.positive("substrate_conductivity", material.conductivity(plate.temperature), "W/(m K)");
  // The plate that conducts (issue 18; dem/substrate.hpp): a finite-volume block under the bed.
  plate.conducting = t.choice("substrate_model", "isothermal", {"isothermal", "conducting"}) == "conducting";
  dem::SubstrateParameters& b = tp.substrate;
  b.conductivity = plate.conductivity;
  b.depth = t.positive("substrate_depth", 200e-6, "m (of the conducting block)");
  b.cell = t.positive("substrate_cell", 10e-6, "m (edge of its cells)");
  b.density = t.positive("substrate_density", material.density(plate.temperature), "kg/m³");
  b.specific_heat =
      t.positive("substrate_specific_heat", material.specific_heat(plate.temperature), "J/(kg K)");
  b.bottom_held = t.choice("substrate_bottom", "held", {"held", "insulated"}) == "held";
  const std::vector<double> extent = t.numbers("substrate_extent", {});
  if (!extent.empty()) {
    if (extent.size() != 4 || !(extent[1] > extent[0]) || !(extent[3] > extent[2]))
      t.fail("substrate_extent",
             "accepted: [x0, x1, y0, y1] in m with x1 > x0, y1 > y0 (default: the bed's extent)");
    b.x0 = extent[0];
    b.x1 = extent[1];
    b.y0 = extent[2];
    b.y1 = extent[3];
  }
  if (plate.conducting) {
    if (!substrate) t.fail("substrate_model", "\"conducting\" needs thermal.substrate = true");
    dem::SubstrateParameters probe = b;
    if (probe.x0 == probe.x1) probe.x1 = probe.x0 + b.cell, probe.y1 = probe.y0 + b.cell;
    try {
      probe.validate();
    } catch (const Error& e) {
      t.fail("substrate_cell", e.what());
    }
  }
  if (substrate) tp.plates.push_back(plate);
}

}  // namespace

void read_laser_dem(TomlReader& root, const ScenarioScope& sc, LaserDemSettings& ld) {
  Vec3 lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300};
  {
    auto b = root.table("bed");
    ld.particles = read_particles_at(
        b, "file", ld.bed_file, "a laser_dem scenario needs bed.file (the particles.csv of a settled bed)",
        "the bed holds no particles");
    for (const auto& p : ld.particles) {
      lo = {std::min(lo.x, p.position.x - p.radius), std::min(lo.y, p.position.y - p.radius),
            std::min(lo.z, p.position.z - p.radius)};
      hi = {std::max(hi.x, p.position.x + p.radius), std::max(hi.y, p.position.y + p.radius),
            std::max(hi.z, p.position.z + p.radius)};
    }
    ld.container_size =
        b.vec3("container", {std::max(hi.x, 0.0), std::max(hi.y, 0.0), 2.0 * std::max(hi.z, 0.0)});
    b.finish();
  }
  {
    auto m = root.table("material");
    auto mat = read_material(m, {.youngs_modulus_scale = true});
    ld.material_name = mat.name;
    ld.youngs_modulus_scale = mat.youngs_modulus_scale;
    ld.material = std::move(mat.material);
    // The scale goes into the E(Θ) table itself, so the temperature-dependent softening of the
    // thermo-mechanical mode keeps it.
    std::vector<double> e = ld.material.youngs_modulus.y();
    for (double& v : e) v *= ld.youngs_modulus_scale;
    ld.material.youngs_modulus = material::Table(ld.material.youngs_modulus.x(), e, "scaled E");
    m.finish();
  }
  ld.mode = root.choice("mode", "thermal");
  ld.gravity = root.vec3("gravity", {0, 0, -9.81});
  {
    auto t = root.table("time");
    ld.dt = t.positive("dt", ld.mode == "thermal" ? 1e-6 : 1e-8, "s");
    ld.end_time = t.positive("end", 1e-3, "s");
    if (ld.end_time < ld.dt) t.fail("end", "must be at least one time step");
    t.finish();
  }
  if (ld.mode == "thermo_mechanical") {
    auto c = root.table("contact");
    ld.contact.poisson_ratio = ld.material.poisson_ratio;  // Mindlin's tangential stiffness ratio
    read_contact(c, ld.contact);
    c.finish();
    auto n = root.table("neighbour");
    ld.skin = n.positive("skin", 0.3, "(units of r_max)");
    n.finish();
  }
  double pulse = 0.0;
  {
    auto b = root.table("beam");
    const Vec3 centre{0.5 * (lo.x + hi.x), 0.5 * (lo.y + hi.y), hi.z + 1e-4};
    ld.beam = read_beam(b, centre, &pulse);
    // The beam must hit the bed: its axis through the focal point must cross the bed's footprint.
    // A scan path or track: every exposure segment over the bed (and a warning if longer than the run).
    const bool has_path = check_beam_path(b, ld.beam, lo, hi, ld.end_time, "the bed");
    const laser::BeamState s0 = ld.beam.state(0.0);
    if (!has_path && std::fabs(s0.direction.z) > 0.5) {
      const double tz = (hi.z - s0.focal_point.z) / s0.direction.z;
      const Vec3 at = s0.focal_point + tz * s0.direction;
      if (at.x < lo.x - s0.radius || at.x > hi.x + s0.radius || at.y < lo.y - s0.radius ||
          at.y > hi.y + s0.radius)
        b.fail("focal_point",
               fmt::format("the beam (axis at x = {:g}, y = {:g} m, radius {:g} m) misses the bed, which "
                           "spans x in [{:g}, {:g}], y in [{:g}, {:g}] m",
                           at.x, at.y, s0.radius, lo.x, hi.x, lo.y, hi.y));
    }
    ld.beam_energy = ld.beam.energy(0.0, ld.end_time);
    b.finish();
  }
  ld.source = root.choice("source", "rays");
  // Both source tables are read (and validated), so a file can switch with --set source=...
  {
    auto r = root.table("rays");
    ld.rays = read_rays(r, pulse, sc.seed);
    r.finish();
  }
  {
    auto v = root.table("volumetric");
    ld.volumetric = read_volumetric(v, 0.36, 200e-6);
    v.finish();
  }
  {
    auto t = root.table("thermal");
    auto& tp = ld.thermal;
    const std::string law = t.choice("law", "thesis");
    tp.law = law == "thesis" ? dem::ConductanceLaw::thesis
                             : (law == "liggghts" ? dem::ConductanceLaw::liggghts
                                                  : dem::ConductanceLaw::batchelor_obrien);
    tp.contact_radius = t.choice("contact_radius", "intersection") == "hertz"
                            ? dem::ContactRadiusModel::hertz
                            : dem::ContactRadiusModel::intersection;
    tp.contact_conductivity = t.choice("contact_conductivity", "particle_temperatures") == "mean_temperature"
                                  ? dem::ContactConductivity::mean_temperature
                                  : dem::ContactConductivity::particle_temperatures;
    tp.integrator = t.choice("integrator", "trapezoidal") == "trapezoidal"
                        ? dem::ThermalIntegrator::trapezoidal
                        : dem::ThermalIntegrator::explicit_euler;
    tp.tolerance = t.positive("tolerance", 1e-9, "K");
    tp.max_iterations = static_cast<int>(t.integer("max_iterations", 50, 1, 10000));
    tp.surface.enabled = t.boolean("surface_losses", false);
    tp.surface.convection_coefficient = t.non_negative("convection_coefficient", 40.0, "W/(m² K)");
    tp.surface.emissivity = t.number("emissivity", 0.30, "ε in [0, 1]");
    if (tp.surface.emissivity < 0 || tp.surface.emissivity > 1) t.fail("emissivity", "accepted: ε in [0, 1]");
    tp.surface.ambient_temperature = t.positive("ambient_temperature", 363.0, "K");
    read_gas_and_substrate(t, ld.material, tp);  // issue 18 (docs/thermal_dem.md)
    tp.accumulate_absorbed_energy = true;
    t.finish();
  }
}

}  // namespace slmsim::io
