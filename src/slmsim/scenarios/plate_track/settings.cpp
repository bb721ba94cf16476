#include "slmsim/scenarios/plate_track/settings.hpp"

#include <fmt/format.h>

#include <cmath>

#include "slmsim/io/read_otm.hpp"
#include "slmsim/io/scenario.hpp"
#include "slmsim/io/solver_settings.hpp"
#include "slmsim/io/toml_reader.hpp"

namespace slmsim::io {

namespace {

void read_material(TomlReader& root, PlateTrackSettings& o) {
  auto m = root.table("material");
  o.material_name = m.choice("preset", "IN625");
  o.material = material::preset(o.material_name);
  // Constant properties (the Eagar–Tsai verification): c_p and k replace the tables.
  if (const auto c =
          m.optional_number("specific_heat", "a constant c_p > 0 in J/(kg K) (replaces the table)")) {
    if (!(*c > 0)) m.fail("specific_heat", "accepted: a constant c_p > 0 in J/(kg K)");
    o.material.specific_heat = material::Table(*c);
  }
  if (const auto k = m.optional_number("conductivity", "a constant k > 0 in W/(m K) (replaces the table)")) {
    if (!(*k > 0)) m.fail("conductivity", "accepted: a constant k > 0 in W/(m K)");
    o.material.conductivity = material::Table(*k);
  }
  if (const auto r = m.optional_number("density", "a density > 0 in kg/m³ (replaces the preset's)")) {
    if (!(*r > 0)) m.fail("density", "accepted: a density > 0 in kg/m³");
    o.material.density = material::Table(*r);
  }
  o.material.melting_interval =
      m.positive("melting_interval", o.material.melting_interval, "K (solidus to liquidus)");
  o.material.latent_heat_fusion =
      m.non_negative("latent_heat_fusion", o.material.latent_heat_fusion, "J/kg (latent heat of melting)");
  o.material.latent_heat_vaporisation = m.non_negative(
      "latent_heat_vaporisation", o.material.latent_heat_vaporisation, "J/kg (latent heat of evaporation)");
  o.material.finalise();
  m.finish();
  o.constant_properties = o.material.specific_heat.is_constant() && o.material.conductivity.is_constant() &&
                          o.material.latent_heat_fusion == 0.0 && o.material.latent_heat_vaporisation == 0.0;
  o.melt_temperature = o.material.melting_temperature - 0.5 * o.material.melting_interval;
}

// A length that must be a whole number of spacings (the plate's faces lie on lattice planes).
// The width counts twice (the half plate y ≥ 0 is simulated): its half must be a whole number.
double lattice_length(TomlReader& t, const std::string& key, double fallback, double h) {
  const double v = t.positive(key, fallback, "m");
  t.plausible(key, v, 1e-5, 0.05, "m", "plate dimension");
  const double f = key == "width" ? 0.5 : 1.0, n = std::round(f * v / h);
  if (n < 2 || std::abs(f * v - n * h) > 1e-6 * h)
    t.fail(key, fmt::format("{}{:g} m is not a whole number (≥ 2) of plate.spacing = {:g} m{}",
                            key == "width" ? "half of " : "", v, h,
                            key == "width" ? " (the half plate y ≥ 0 is simulated)" : ""));
  return n * h / f;
}

}  // namespace

void read_plate_track(TomlReader& root, Scenario& sc) {
  PlateTrackSettings& o = sc.emplace_settings<PlateTrackSettings>();
  read_material(root, o);
  {
    auto p = root.table("plate");
    o.spacing = p.positive("spacing", 5e-6, "m (node spacing h, uniform)");
    p.plausible("spacing", o.spacing, 1e-7, 1e-3, "m", "node spacing");
    o.length = lattice_length(p, "length", 120 * o.spacing, o.spacing);
    o.width = lattice_length(p, "width", 60 * o.spacing, o.spacing);
    o.depth = lattice_length(p, "depth", 20 * o.spacing, o.spacing);
    o.initial_temperature = p.positive("initial_temperature", 300.0, "K");
    p.finish();
  }
  {
    auto b = root.table("beam");
    o.power = b.positive("power", 200.0, "W (emitted)");
    o.absorptivity = b.positive("absorptivity", 0.35, "(fraction of the power absorbed at the surface)");
    if (o.absorptivity > 1.0) b.fail("absorptivity", "accepted: a fraction in (0, 1]");
    o.speed = b.positive("speed", 0.8, "m/s (along +x)");
    o.radius = b.positive("radius", 50e-6, "m (1/e² radius of the Gaussian, σ = radius/2)");
    b.plausible("radius", o.radius, 1e-6, 1e-3, "m", "beam radius");
    o.start = b.non_negative("start", 0.0, "m (x of the beam centre at t = 0)");
    b.finish();
  }
  {
    auto t = root.table("time");
    o.dt = t.positive("dt", 0.5 * o.spacing / o.speed, "s (default: half a spacing of beam travel)");
    o.end_time = t.positive("end", 0.0 + (o.length - o.start) / o.speed * 0.75, "s");
    if (o.end_time < o.dt) t.fail("end", "must be at least one time step");
    const double x_end = o.start + o.speed * o.end_time;
    if (x_end > o.length)
      t.fail("end",
             fmt::format("the beam reaches x = {:g} m at t = {:g} s, beyond the plate (length {:g} m); "
                         "accepted: beam.start + beam.speed × time.end ≤ plate.length",
                         x_end, o.end_time, o.length));
    t.finish();
  }
  {
    auto s = root.table("solver");
    o.solver.scheme =
        s.choice("scheme", "crank_nicolson", {"backward_euler", "crank_nicolson"}) == "backward_euler"
            ? otm::TimeScheme::backward_euler
            : otm::TimeScheme::crank_nicolson;
    read_thermal_iteration(s, o.solver, 1e-6, 1e-10);
    s.finish();
  }
  read_linear_solver(root, o.solver.linear);
  {
    auto l = root.table("lme");
    o.lme.gamma = l.positive("gamma", 1.8, "(β = γ/h²)");
    o.lme.enlarge = l.positive("enlarge", 1.01, "(factor on the support radius, ≥ 1)");
    if (o.lme.enlarge < 1) l.fail("enlarge", "accepted: ≥ 1");
    l.finish();
  }
  {
    auto p = root.table("pool");
    o.probe_spacing = p.positive("probe_spacing", 0.5, "(× plate.spacing: spacing of the melt-pool probes)");
    if (o.probe_spacing > 1.0) p.fail("probe_spacing", "accepted: a fraction in (0, 1]");
    p.finish();
  }
  const double margin = o.length - (o.start + o.speed * o.end_time);
  if (margin < 1.25 * o.radius)  // 2.5 σ: the Gaussian beyond the end is cut off
    sc.warnings.push_back(
        fmt::format("plate_track: the beam ends {:g} m before the end of the plate, less than "
                    "1.25 beam radii: part of the beam misses the plate",
                    margin));
}

}  // namespace slmsim::io
