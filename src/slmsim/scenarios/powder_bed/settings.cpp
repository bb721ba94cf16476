#include "slmsim/scenarios/powder_bed/settings.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <utility>

#include "slmsim/core/constants.hpp"
#include "slmsim/dem/time_step.hpp"
#include "slmsim/io/read_dem.hpp"
#include "slmsim/io/read_material.hpp"
#include "slmsim/io/readers.hpp"
#include "slmsim/io/toml_reader.hpp"

namespace slmsim::io {

namespace {

// Largest generated powder bed (also the most records a particle file may hold).
constexpr std::int64_t kMaxParticles = 1'000'000;
// Largest container, in cells of one particle diameter (2 r_max) per edge.
constexpr double kMaxContainerCells = 1e7;
// Beyond these a value was almost surely meant in µm or mm (units are SI).
constexpr double kMaxPlausibleRadius = 5e-3;    // m: a powder particle radius
constexpr double kMaxPlausibleContainer = 0.2;  // m: a container edge

// [material]
void read_powder_material(TomlReader& root, PowderBedSettings& pb) {
  auto m = root.table("material");
  auto mat = read_material(m, {.youngs_modulus_scale = true});
  pb.material_name = mat.name;
  pb.youngs_modulus_scale = mat.youngs_modulus_scale;
  pb.material = std::move(mat.material);
  m.finish();
}

// [powder]: the source and the radius distribution; r_max_all/r_min_all over it and a particle file.
void read_powder(TomlReader& root, PowderBedSettings& pb, double& r_max_all, double& r_min_all) {
  auto p = root.table("powder");
  pb.source = p.choice("source", "generate");
  if (pb.source == "file") {
    pb.particles =
        read_particles_at(p, "file", pb.particle_file,
                          "powder.source = \"file\" needs powder.file (a particles.csv of an earlier run)",
                          "the particle file holds no particles");
  }
  // Bounded before anything is allocated: a bed of a million particles needs about a GiB.
  const std::int64_t count = p.integer("count", 1608, 1, kMaxParticles);
  pb.count = static_cast<std::size_t>(count);
  const std::string dist = p.choice("distribution", "uniform");
  auto& r = pb.radii;
  r.r_min = p.positive("r_min", 60e-6, "m");
  p.plausible("r_min", r.r_min, 0.0, kMaxPlausibleRadius, "m", "a powder particle radius");
  if (r.r_min < 1e-7)
    p.fail("r_min",
           fmt::format("{:g} m is below 0.1 µm; accepted: a powder radius of at least 1e-7 m", r.r_min));
  r.r_max = p.positive("r_max", 70e-6, "m");
  p.plausible("r_max", r.r_max, 0.0, kMaxPlausibleRadius, "m", "a powder particle radius");
  if (r.r_min > r.r_max)
    p.fail("r_min", fmt::format("r_min = {:g} m exceeds r_max = {:g} m; accepted: 0 < r_min ≤ r_max", r.r_min,
                                r.r_max));
  if (dist == "uniform") {
    r.kind = dem::RadiusDistributionKind::uniform;
  } else if (dist == "normal") {
    r.kind = dem::RadiusDistributionKind::normal;
    r.mean = p.positive("mean", 0.5 * (r.r_min + r.r_max), "m");
    r.sigma = p.positive("sigma", (r.r_max - r.r_min) / 4.0, "m");
  } else {
    if (p.has("d50") || p.has("d10") || p.has("d90")) {  // the quantiles, all three
      const double d10 = p.positive("d10", 0.0, "m"), d50 = p.positive("d50", 0.0, "m"),
                   d90 = p.positive("d90", 0.0, "m");
      if (!(d10 < d50 && d50 < d90)) p.fail("d50", "need D10 < D50 < D90 (diameters in m)");
      r = dem::lognormal_from_quantiles(d10, d50, d90, r.r_min, r.r_max);
    } else {
      r.kind = dem::RadiusDistributionKind::lognormal;
      r.mean = p.positive("mean", 0.5 * (r.r_min + r.r_max), "m");
      r.sigma = p.positive("sigma", (r.r_max - r.r_min) / 4.0, "m");
    }
  }
  pb.initial_temperature = p.positive("temperature", 300.0, "K");
  r_max_all = r.r_max;
  r_min_all = r.r_min;
  for (const auto& rec : pb.particles) {
    r_max_all = std::max(r_max_all, rec.radius);
    r_min_all = std::min(r_min_all, rec.radius);
  }
  p.finish();
}

// [container], bounded before anything is allocated.
void read_container(TomlReader& root, PowderBedSettings& pb, double r_max_all) {
  auto c = root.table("container");
  pb.container_size = c.vec3("size", {1e-3, 1e-3, 5e-3});
  if (!(pb.container_size.x > 0 && pb.container_size.y > 0 && pb.container_size.z > 0))
    c.fail("size", "all three edge lengths must be positive (m)");
  const double longest = std::max({pb.container_size.x, pb.container_size.y, pb.container_size.z});
  const std::string si_hint =
      longest > kMaxPlausibleContainer
          ? fmt::format("; an edge of {:g} m is implausible (units are SI: 1 mm = 1e-3)", longest)
          : std::string{};
  if (std::min(pb.container_size.x, pb.container_size.y) < 2 * r_max_all)
    c.fail("size", "the container must be wider than one particle diameter (2 r_max)");
  // The neighbour grid and the packing analysis bin the container into cells of one particle
  // diameter: bound their number before anything is allocated.
  {
    const auto cells = [&](double length) { return std::floor(length / (2.0 * r_max_all)) + 1.0; };
    const double n = cells(pb.container_size.x) * cells(pb.container_size.y) * cells(pb.container_size.z);
    if (!(n <= kMaxContainerCells))
      c.fail("size",
             fmt::format("the container is {:.3g} particle diameters (2 r_max = {:g} m) in volume; accepted: "
                         "at most {:g}{}",
                         n, 2.0 * r_max_all, kMaxContainerCells, si_hint));
  }
  c.plausible("size", longest, 0.0, kMaxPlausibleContainer, "m", "a container edge");
  pb.walls = c.choice("walls", "planes");
  if (pb.walls == "particles") {
    pb.wall_particle_radius = c.positive("wall_particle_radius", r_max_all, "m");
    // The floor and four sides are tiled with wall particles: bound their number before allocation.
    const auto per_edge = [&](double length) {
      return std::ceil(length / (2.0 * pb.wall_particle_radius)) + 1.0;
    };
    const double nx = per_edge(pb.container_size.x), ny = per_edge(pb.container_size.y),
                 nz = per_edge(pb.container_size.z);
    const double walls = nx * ny + 2.0 * nz * (nx + ny);
    if (!(walls <= static_cast<double>(kMaxParticles)))
      c.fail(
          "walls",
          fmt::format("the container walls would need {:.3g} wall particles of radius {:g} m (at most {}); "
                      "use walls = \"planes\", a larger container.wall_particle_radius or a smaller "
                      "container.size",
                      walls, pb.wall_particle_radius, kMaxParticles));
  }
  c.finish();
}

// [fill]
void read_fill(TomlReader& root, PowderBedSettings& pb) {
  auto f = root.table("fill");
  pb.fill.bottom = f.non_negative("bottom", 0.0, "m");
  if (!(pb.fill.bottom < pb.container_size.z))
    f.fail("bottom", fmt::format("{:g} m is not below the container top (container.size z = {:g} m)",
                                 pb.fill.bottom, pb.container_size.z));
  pb.fill.gap = f.non_negative("gap", 0.02, "(fraction of 2 r_max)");
  pb.fill.jitter = f.number("jitter", 0.5, "a number in [0, 1]");
  if (pb.fill.jitter < 0 || pb.fill.jitter > 1) f.fail("jitter", "accepted: a number in [0, 1]");
  f.finish();
}

// [time], with the stable Hertz step.
void read_powder_time(TomlReader& root, PowderBedSettings& pb, double r_min_all) {
  auto t = root.table("time");
  pb.dt = t.positive("dt", 1e-8, "s");
  pb.end_time = t.positive("end", 0.1, "s");
  pb.steps_per_contact = t.positive("steps_per_contact", 20.0, "(Hertz contact time / Δt, minimum)");
  pb.allow_unstable_dt = t.boolean("allow_unstable_dt", false);
  pb.stable_dt = dem::stable_time_step(pb.material, pb.youngs_modulus_scale, r_min_all, pb.container_size.z,
                                       norm(pb.gravity), pb.steps_per_contact);
  if (pb.dt > pb.stable_dt && !pb.allow_unstable_dt)
    t.fail(
        "dt",
        fmt::format("Δt = {:g} s exceeds the stable limit {:.3g} s of the Hertz contact (contact time / {:g} "
                    "for the smallest pair at the free-fall impact speed); use a smaller time.dt or set "
                    "time.allow_unstable_dt = true",
                    pb.dt, pb.stable_dt, pb.steps_per_contact));
  t.finish();
}

// [settle], with the optional soft first stage.
void read_settle(TomlReader& root, PowderBedSettings& pb, double r_min_all, double r_max_all) {
  auto s = root.table("settle");
  pb.settle = s.boolean("enabled", true);
  const double r_mean = 0.5 * (r_min_all + r_max_all);
  const double m_mean = pb.material.density(300.0) * 4.0 / 3.0 * constants::pi * r_mean * r_mean * r_mean;
  pb.settle_kinetic_energy = s.positive("kinetic_energy_per_particle", 0.5 * m_mean * 1e-6,
                                        "J (default: a particle of mean size at 1 mm/s)");
  pb.settle_hold_time = s.non_negative("hold_time", 1e-3, "s");
  pb.settle_check_interval = s.positive("check_interval", 1e-4, "s");
  pb.presettle_scale = s.non_negative("presettle_youngs_modulus_scale", 0.0,
                                      "(factor on E for a first, soft settling stage; 0: off)");
  if (pb.presettle_scale >= 1)
    s.fail("presettle_youngs_modulus_scale", "accepted: 0 (off) or a factor in (0, 1)");
  // Read (and validate) the soft-stage keys even when the stage is off, so a file can switch it with --set.
  const double soft_scale = pb.presettle_scale > 0 ? pb.presettle_scale : 1e-3;
  const double limit = dem::stable_time_step(pb.material, pb.youngs_modulus_scale * soft_scale, r_min_all,
                                             pb.container_size.z, norm(pb.gravity), pb.steps_per_contact);
  pb.presettle_dt =
      s.positive("presettle_dt", std::min(limit, 50 * pb.dt), "s (time step of the soft stage)");
  if (pb.presettle_scale > 0 && pb.presettle_dt > limit && !pb.allow_unstable_dt)
    s.fail("presettle_dt", fmt::format("Δt = {:g} s exceeds the stable limit {:.3g} s of the soft stage",
                                       pb.presettle_dt, limit));
  pb.presettle_ramp_time =
      s.positive("presettle_ramp_time", 2e-3, "s (geometric ramp of E to the real value)");
  s.finish();
}

// Capacity check (only for generated beds).
void check_capacity(TomlReader& root, const PowderBedSettings& pb, double r_max_all) {
  if (pb.source == "generate") {
    dem::LatticeFill f = pb.fill;
    f.lo = {0, 0, 0};
    f.hi = pb.container_size;
    // No overflow in the lattice shape: the container was bounded to kMaxContainerCells above.
    const std::size_t cap = dem::lattice_capacity(f, r_max_all);
    if (pb.count > cap) {
      auto p = root.table("powder");
      p.fail("count",
             fmt::format(
                 "{} particles of radius up to {:g} m do not fit into the container {:g} x {:g} x {:g} m "
                 "(its initial lattice holds {}); make container.size taller or lower powder.count",
                 pb.count, r_max_all, pb.container_size.x, pb.container_size.y, pb.container_size.z, cap));
    }
  }
}

}  // namespace

void read_powder_bed(TomlReader& root, PowderBedSettings& pb) {
  read_powder_material(root, pb);
  double r_max_all = 0.0, r_min_all = 0.0;
  read_powder(root, pb, r_max_all, r_min_all);
  read_container(root, pb, r_max_all);
  read_fill(root, pb);
  {
    auto c = root.table("contact");
    pb.contact.poisson_ratio = pb.material.poisson_ratio;  // Mindlin's tangential stiffness ratio
    read_contact(c, pb.contact);
    c.finish();
  }
  pb.gravity = root.vec3("gravity", {0, 0, -9.81});
  read_powder_time(root, pb, r_min_all);
  read_settle(root, pb, r_min_all, r_max_all);
  {
    auto n = root.table("neighbour");
    pb.skin = n.positive("skin", 0.3, "(units of r_max)");
    n.finish();
  }
  check_capacity(root, pb, r_max_all);
}

}  // namespace slmsim::io
