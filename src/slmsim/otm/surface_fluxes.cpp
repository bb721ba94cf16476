#include "slmsim/otm/surface_fluxes.hpp"

#include <cmath>

#include "slmsim/core/error.hpp"
#include "slmsim/otm/ad_support.hpp"

namespace slmsim::otm {

namespace {

using namespace ad;

// Liquid fraction with its slope (the C¹ smoothstep of mechanics.cpp).
void phi_value_slope(const MechanicsParameters& p, double t, double& phi, double& slope) {
  phi = liquid_fraction(p, t);
  slope = 0.0;
  if (t > p.solidus && t < p.liquidus) {
    const double w = p.liquidus - p.solidus, s = (t - p.solidus) / w;
    slope = 6.0 * s * (1.0 - s) / w;
  }
}

struct Parts {
  double area = 0.0, mass = 0.0, evaporation = 0.0, losses = 0.0;
};

template <class S>
void load(const MechanicsParameters& mp, const SurfaceFluxSettings& s, const LocalContext& c,
          const Eigen::Matrix<S, 13, 1>& z, Eigen::Matrix<S, 4, 1>& out, Parts* parts) {
  using std::sqrt;
  M3<S> dF;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) dF(i, j) = z(3 * i + j);
  const S& theta = z(9);
  const double t = value_of(theta);
  if (!(t > 0.0) || !std::isfinite(t))
    throw Error("OTM surface fluxes: the point temperature is not positive", ErrorKind::physics);
  S jd;
  const M3<S> dFit = inverse_transpose<S>(dF, jd);
  if (!(value_of(jd) > 0.0))
    throw Error("OTM surface fluxes: det ΔF is not positive (inverted surface point)", ErrorKind::physics);
  const V3<S> v = dFit * c.normal_n.template cast<S>();
  const S nv = sqrt(v.dot(v));
  const S area = jd * nv * S(c.area_n);
  const V3<S> n = v / nv;
  V3<S> f = V3<S>::Zero();
  S q = S(0.0);
  const surface::EvaporationParameters& e = s.vapour;
  const double b = e.latent_heat_vaporisation * e.molar_mass / surface::gas_constant;  // K
  if (s.evaporation) {
    const double mdot = surface::langmuir_mass_flux(e, t);
    const S flux = lift(theta, mdot, mdot * (b / (t * t) - 0.5 / t));  // kg/(m² s)
    q += S(e.latent_heat_vaporisation) * flux * area;
    if (parts) {
      parts->mass = mdot * value_of(area);
      parts->evaporation = e.latent_heat_vaporisation * parts->mass;
    }
  }
  if (s.radiation || s.convection) {
    surface::LossParameters l = s.losses;
    if (!s.radiation) l.emissivity = 0.0;
    if (!s.convection) l.convection_coefficient = 0.0;
    const S loss = lift(theta, surface::loss_flux(l, t), surface::loss_flux_derivative(l, t));  // W/m²
    q += loss * area;
    if (parts) parts->losses = surface::loss_flux(l, t) * value_of(area);
  }
  if (s.recoil) {
    const double pr = surface::recoil_pressure(e, t);
    f += (lift(theta, pr, pr * b / (t * t)) * area) * n;
  }
  if (s.marangoni) {
    double phi, dphi;
    phi_value_slope(mp, t, phi, dphi);
    if (phi > 0.0 || dphi > 0.0) {
      const V3<S> G(z(10), z(11), z(12));
      const V3<S> grad = dFit * G;                      // ∇Θ on the current configuration (K/m)
      const V3<S> tangential = grad - n * n.dot(grad);  // (I − n nᵀ) ∇Θ
      f -= (lift(theta, phi, dphi) * S(mp.surface_tension_slope) * area) * tangential;
    }
  }
  out << f(0), f(1), f(2), q;
  if (parts) parts->area = value_of(area);
}

}  // namespace

void surface_load(const MechanicsParameters& mp, const SurfaceFluxSettings& s, const LocalContext& c,
                  const LocalVector& z, SurfaceLoad& f, SurfaceTangent* D) {
  if (!D) {
    load<double>(mp, s, c, z, f, nullptr);
    return;
  }
  Eigen::Matrix<AD, 4, 1> fa;
  load<AD>(mp, s, c, seeded(z), fa, nullptr);
  split(fa, f, *D);
}

SurfacePointRates surface_rates(const MechanicsParameters& mp, const SurfaceFluxSettings& s,
                                const LocalContext& c, const LocalVector& z) {
  SurfaceLoad f;
  Parts parts;
  load<double>(mp, s, c, z, f, &parts);
  return {parts.area, parts.mass, parts.evaporation, parts.losses};
}

}  // namespace slmsim::otm
