#include "slmsim/material/material.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "slmsim/core/enum_names.hpp"
#include "slmsim/core/error.hpp"

namespace slmsim::material {

ApparentHeatCapacity::ApparentHeatCapacity(const Table& cp, const std::vector<double>& centres,
                                           const std::vector<double>& widths,
                                           const std::vector<double>& latent_heats, double ramp_fraction) {
  require(centres.size() == widths.size() && centres.size() == latent_heats.size(),
          "apparent heat capacity: one width and one latent heat per window");
  require(ramp_fraction >= 0.0 && ramp_fraction <= 0.5,
          "apparent heat capacity: the ramp fraction of the latent windows must lie in [0, 0.5]");
  // A window's c(Θ): the thesis's box c = c̄ + L/ΔΘ (ramp 0), or with ramps of width w = ramp·ΔΘ at both
  // edges, linear from c_p(lo) up to c̄ + L/(ΔΘ − w), constant, and down to c_p(hi): the same enthalpy
  // c̄ ΔΘ + L across the window (H outside the windows unchanged) but a continuous c, i.e. a C¹ H(Θ).
  struct Window {
    double lo, hi, c, ramp, c_lo, c_hi;
    double at(double t) const {
      if (ramp <= 0.0) return c;
      if (t < lo + ramp) return c_lo + (c - c_lo) * (t - lo) / ramp;
      if (t > hi - ramp) return c_hi + (c - c_hi) * (hi - t) / ramp;
      return c;
    }
  };
  std::vector<Window> windows;
  std::vector<double> breaks{0.0};
  for (double x : cp.x())
    if (x > 0.0) breaks.push_back(x);
  for (std::size_t w = 0; w < centres.size(); ++w) {
    require(widths[w] > 0.0, "apparent heat capacity: the latent-heat interval must be positive");
    require(latent_heats[w] >= 0.0, "apparent heat capacity: latent heats must not be negative");
    const double lo = centres[w] - 0.5 * widths[w], hi = centres[w] + 0.5 * widths[w];
    require(lo > 0.0, "apparent heat capacity: the latent-heat interval must lie above 0 K");
    // Thesis §1.3: average of the adjacent heat capacities plus L/ΔΘ (ramps: plus L/(ΔΘ − w)).
    const double ramp = ramp_fraction * widths[w];
    windows.push_back(
        {lo, hi, 0.5 * (cp(lo) + cp(hi)) + latent_heats[w] / (widths[w] - ramp), ramp, cp(lo), cp(hi)});
    breaks.push_back(lo);
    breaks.push_back(hi);
    if (ramp > 0.0) {
      breaks.push_back(lo + ramp);
      breaks.push_back(hi - ramp);
    }
  }
  std::sort(windows.begin(), windows.end(), [](const Window& a, const Window& b) { return a.lo < b.lo; });
  for (std::size_t w = 1; w < windows.size(); ++w)
    require(windows[w].lo >= windows[w - 1].hi,
            "apparent heat capacity: the melting and boiling intervals overlap");
  std::sort(breaks.begin(), breaks.end());
  breaks.erase(std::unique(breaks.begin(), breaks.end()), breaks.end());
  breaks.push_back(breaks.back() + 1.0);

  double h = 0.0;
  for (std::size_t i = 0; i + 1 < breaks.size(); ++i) {
    const double a = breaks[i], b = breaks[i + 1];
    Segment s{a, b, cp(a), (cp(b) - cp(a)) / (b - a), h};
    for (const Window& w : windows)
      if (a >= w.lo && b <= w.hi) {
        s.c0 = w.at(a);
        s.slope = (w.at(b) - w.at(a)) / (b - a);
      }
    h += s.c0 * (b - a) + 0.5 * s.slope * (b - a) * (b - a);
    segments_.push_back(s);
  }
  // Open-ended last segment with the last heat capacity.
  const double tlast = breaks.back();
  segments_.push_back({tlast, std::numeric_limits<double>::infinity(), cp(tlast), 0.0, h});
}

std::size_t ApparentHeatCapacity::find_by_temperature(double t) const {
  const auto it = std::upper_bound(segments_.begin(), segments_.end(), t,
                                   [](double v, const Segment& s) { return v < s.t0; });
  return it == segments_.begin() ? 0 : static_cast<std::size_t>(it - segments_.begin()) - 1;
}

double ApparentHeatCapacity::operator()(double t) const {
  if (segments_.empty()) return 0.0;
  const Segment& s = segments_[find_by_temperature(std::max(t, 0.0))];
  return s.c0 + s.slope * (std::max(t, 0.0) - s.t0);
}

double ApparentHeatCapacity::enthalpy(double t) const {
  if (segments_.empty()) return 0.0;
  if (t <= 0.0) return segments_.front().c0 * t;
  const Segment& s = segments_[find_by_temperature(t)];
  const double u = t - s.t0;
  return s.h0 + s.c0 * u + 0.5 * s.slope * u * u;
}

double ApparentHeatCapacity::temperature(double h) const {
  if (segments_.empty()) return 0.0;
  if (h <= 0.0) return h / segments_.front().c0;
  const auto it = std::upper_bound(segments_.begin(), segments_.end(), h,
                                   [](double v, const Segment& s) { return v < s.h0; });
  const Segment& s = *(it - 1);
  const double dh = h - s.h0;
  // Solve slope/2 u^2 + c0 u − dh = 0 in the cancellation-free form.
  const double u = 2.0 * dh / (s.c0 + std::sqrt(std::max(s.c0 * s.c0 + 2.0 * s.slope * dh, 0.0)));
  return s.t0 + u;
}

const char* phase_name(Phase p) {
  return enum_name(p, std::array{"solid", "melting", "liquid", "evaporating", "vapour"});
}

void Material::finalise() {
  require(melting_temperature > 0 && boiling_temperature > melting_temperature,
          "material '" + name + "': need 0 < melting temperature < boiling temperature");
  apparent_ = ApparentHeatCapacity(specific_heat, {melting_temperature, boiling_temperature},
                                   {melting_interval, boiling_interval},
                                   {latent_heat_fusion, latent_heat_vaporisation}, latent_ramp_fraction);
}

Phase Material::phase_from_enthalpy(double h) const {
  if (h < enthalpy(melting_temperature - 0.5 * melting_interval)) return Phase::solid;
  if (h < enthalpy(melting_temperature + 0.5 * melting_interval)) return Phase::melting;
  if (h < enthalpy(boiling_temperature - 0.5 * boiling_interval)) return Phase::liquid;
  if (h < vaporised_enthalpy()) return Phase::evaporating;
  return Phase::vapour;
}

double Material::vaporised_enthalpy() const { return enthalpy(boiling_temperature + 0.5 * boiling_interval); }

double Material::liquid_fraction(double h) const {
  const double h0 = enthalpy(melting_temperature - 0.5 * melting_interval);
  const double h1 = enthalpy(melting_temperature + 0.5 * melting_interval);
  return std::clamp((h - h0) / (h1 - h0), 0.0, 1.0);
}

namespace {

// Pure iron. Sources and confidence in docs/materials.md §1–2.
Material iron() {
  Material m;
  m.name = "iron";
  m.density = Table(7874.0);  // RT density; DEM masses use it (liquid 7035 at T_m, docs/materials.md §2)
  // E(Θ): 211 GPa at RT [V]; the decrease with temperature is an engineering estimate [M]
  // (roughly linear softening to ~40 % at 1200 K and a small residual near T_m).
  m.youngs_modulus = Table({300, 800, 1200, 1600, 1811}, {211e9, 170e9, 120e9, 60e9, 20e9}, "iron E");
  m.poisson_ratio = 0.29;
  // c_p(Θ) from the NIST Shomate fit evaluated in docs/materials.md §1 [V][N]; liquid 835 J/(kg K).
  m.specific_heat = Table({300, 500, 700, 900, 1000, 1040, 1100, 1200, 1500, 1800, 1811, 1812},
                          {450, 532, 620, 770, 973, 1462, 831, 730, 703, 762, 762, 835}, "iron c_p");
  // k(Θ): 80.2 (300 K), 54.7 (600 K), 28.3 (1200 K) [V]; 1800 K and liquid ~ 35-40 W/(m K) [M].
  m.conductivity = Table({300, 600, 1200, 1811, 1812}, {80.2, 54.7, 28.3, 33.0, 38.0}, "iron k");
  m.melting_temperature = 1811.0;
  m.boiling_temperature = 3134.0;
  m.latent_heat_fusion = 247.3e3;
  m.latent_heat_vaporisation = 6.088e6;
  m.melting_interval = 10.0;
  m.boiling_interval = 10.0;
  m.thermal_expansion = 11.8e-6;
  m.liquid_viscosity = 5.85e-3;
  m.liquid_viscosity_activation = 2694.85;  // log10(η/mPa s) = −0.7209 + 2694.85/Θ (Assael 2006)
  m.surface_tension = 1.92;
  m.surface_tension_slope = -3.97e-4;
  m.finalise();
  return m;
}

// AISI 316L: Kim 1975 (ρ, c_p) and Pichler et al. 2022 (k), as in docs/materials.md §3; latent heats from
// ORNL mist.
Material steel_316l() {
  Material m;
  m.name = "316L";
  std::vector<double> t, rho, cp, k;
  for (int i = 0; i <= 11; ++i) {  // 300 K to 1675 K in steps of 125 K
    const double T = 300.0 + 125.0 * i;
    t.push_back(T);
    rho.push_back(8084.2 - 0.42086 * T - 3.8942e-5 * T * T);
    cp.push_back(459.29 + 0.1329 * T);
    k.push_back(6.38 + 1.9e-2 * T - 2.45e-6 * T * T);
  }
  for (double T : {1708.0, 2000.0, 2500.0, 3000.0}) {
    t.push_back(T);
    rho.push_back(7432.7 + 0.039338 * T - 1.8007e-4 * T * T);
    cp.push_back(795.49);
    k.push_back(2.27 + 1.76e-2 * T - 1.39e-6 * T * T);
  }
  m.density = Table(7954.0);
  m.youngs_modulus =
      Table({300, 800, 1200, 1600, 1690}, {193e9, 160e9, 120e9, 60e9, 20e9}, "316L E");  // [M] beyond RT
  m.poisson_ratio = 0.26;
  m.specific_heat = Table(t, cp, "316L c_p");
  m.conductivity = Table(t, k, "316L k");
  m.melting_temperature = 0.5 * (1675.0 + 1708.0);
  m.melting_interval = 1708.0 - 1675.0;  // solidus to liquidus
  m.boiling_temperature = 3090.0;
  m.boiling_interval = 10.0;
  m.latent_heat_fusion = 2.68e5;
  m.latent_heat_vaporisation = 7.41e6;
  m.thermal_expansion = 1.7e-5;  // [M]
  m.liquid_viscosity = 2.23e-3;
  m.surface_tension = 1.593;
  m.surface_tension_slope = 1.9e-4;
  m.finalise();
  return m;
}

// Inconel 625 (UNS N06625), the alloy of AM-Bench 2018's single tracks. Solid c_p(Θ) and k(Θ) from the
// Special Metals data sheet (SMC-063, Table 3; °C converted to K), extrapolated linearly with the slope of
// the last interval to the solidus; solidus/liquidus 1290/1350 °C (same sheet); latent heat of fusion from
// Mills 2002; liquid c_p and k, boiling point and latent heat of vaporisation are estimates. All in
// docs/materials.md §9.
Material inconel_625() {
  Material m;
  m.name = "IN625";
  const double c0 = 273.15, solidus = 1290.0 + c0, liquidus = 1350.0 + c0;
  const std::vector<double> tc{21, 93, 204, 316, 427, 538, 649, 760, 871, 982, 1093};
  const std::vector<double> cp_sheet{410, 427, 456, 481, 511, 536, 565, 590, 620, 645, 670};
  const std::vector<double> k_sheet{9.8, 10.8, 12.5, 14.1, 15.7, 17.5, 19.0, 20.8, 22.8, 25.2};
  std::vector<double> tcp, cp, tk, k;
  for (std::size_t i = 0; i < tc.size(); ++i) {
    tcp.push_back(tc[i] + c0);
    cp.push_back(cp_sheet[i]);
    if (i < k_sheet.size()) {
      tk.push_back(tc[i] + c0);
      k.push_back(k_sheet[i]);
    }
  }
  const auto extrapolate = [](const std::vector<double>& x, const std::vector<double>& y, double at) {
    const std::size_t n = x.size();
    return y[n - 1] + (y[n - 1] - y[n - 2]) / (x[n - 1] - x[n - 2]) * (at - x[n - 1]);
  };
  const double cp_solidus = extrapolate(tcp, cp, solidus), k_solidus = extrapolate(tk, k, solidus);
  tcp.push_back(solidus);
  cp.push_back(cp_solidus);
  tcp.push_back(liquidus);
  cp.push_back(720.0);  // liquid, estimate (docs/materials.md §9)
  tk.push_back(solidus);
  k.push_back(k_solidus);
  tk.push_back(liquidus);
  k.push_back(30.0);  // liquid, estimate
  m.density = Table(8440.0);
  m.youngs_modulus = Table({21 + c0, 871 + c0, solidus}, {207.5e9, 147.5e9, 20e9}, "IN625 E");  // [M] at Θ_s
  m.poisson_ratio = 0.278;
  m.specific_heat = Table(tcp, cp, "IN625 c_p");
  m.conductivity = Table(tk, k, "IN625 k");
  m.melting_temperature = 0.5 * (solidus + liquidus);
  m.melting_interval = liquidus - solidus;
  m.latent_heat_fusion = 2.27e5;
  m.boiling_temperature = 3190.0;      // estimate: nickel's boiling point
  m.latent_heat_vaporisation = 6.3e6;  // estimate: nickel's
  m.boiling_interval = 10.0;
  m.thermal_expansion = 12.8e-6;
  m.liquid_viscosity = 7.0e-3;        // estimate (Ni-base melts)
  m.surface_tension = 1.8;            // estimate (Ni-base melts)
  m.surface_tension_slope = -3.7e-4;  // estimate
  m.finalise();
  return m;
}

}  // namespace

std::vector<std::string> preset_names() { return {"iron", "316L", "IN625"}; }

Material preset(const std::string& name) {
  if (name == "iron" || name == "Fe") return iron();
  if (name == "316L" || name == "316l") return steel_316l();
  if (name == "IN625" || name == "in625") return inconel_625();
  throw Error("unknown material '" + name + "'; accepted: iron, 316L, IN625");
}

}  // namespace slmsim::material
