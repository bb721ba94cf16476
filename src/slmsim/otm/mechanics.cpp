#include "slmsim/otm/mechanics.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include "slmsim/core/error.hpp"
#include "slmsim/otm/ad_support.hpp"

namespace slmsim::otm {

namespace {

using namespace ad;

template <class S>
S phi_of(const MechanicsParameters& p, const S& theta) {
  const double t = value_of(theta);
  if (t <= p.solidus) return S(0.0);
  if (t >= p.liquidus) return S(1.0);
  // C¹ smoothstep s²(3 − 2s) instead of the linear ramp: φ' is continuous at the solidus and the
  // liquidus, so Newton does not cycle when a point's temperature crosses them (docs/otm_mechanics.md).
  const S s = (theta - p.solidus) / (p.liquidus - p.solidus);
  return s * s * (3.0 - 2.0 * s);
}

template <class S>
S gamma_of(const MechanicsParameters& p, const S& theta) {
  if (p.isothermal_surface_energy) return S(std::max(p.surface_tension, 0.0));
  S g = p.surface_tension + p.surface_tension_slope * (theta - p.surface_tension_temperature);
  if (value_of(g) < 0.0) return S(0.0);
  return g;
}

// E(Θ)/E(Θ₀) (1 without a table), with its derivative for the tangent.
template <class S>
S modulus_factor_of(const MechanicsParameters& p, const S& theta) {
  if (p.modulus_factor.is_constant()) return S(p.modulus_factor(value_of(theta)));
  double f0, f1;
  table_value_slope(p.modulus_factor, value_of(theta), f0, f1);
  return lift(theta, f0, f1);
}

template <class S>
S viscosity_of(const MechanicsParameters& p, const S& theta) {
  using std::exp;
  if (p.viscosity_activation == 0.0) return S(p.viscosity);
  return S(p.viscosity) * exp(S(std::log(10.0) * p.viscosity_activation) *
                              (S(1.0) / theta - S(1.0 / p.viscosity_temperature)));
}

// Kirchhoff stress of the blend; also returns U_b''(J) (blended) for the heating term.
template <class S>
M3<S> tau_of(const MechanicsParameters& p, const M3<S>& F, const M3<S>& dF, const S& J, const S& theta,
             double dt, S& upp_blend) {
  using std::pow;
  const S phi = phi_of(p, theta);
  const S dth = theta - p.reference_temperature;
  const M3<S> I = M3<S>::Identity();
  const S ef = modulus_factor_of(p, theta);
  const S ks = S(0.5 * p.bulk_modulus) * ef, kl = S(0.5 * p.liquid_bulk_modulus);
  const S inv_j = S(1.0) / J;
  const S up_s = ks * (J - inv_j), upp_s = ks * (S(1.0) + inv_j * inv_j);
  const S up_l = kl * (J - inv_j), upp_l = kl * (S(1.0) + inv_j * inv_j);
  const S three_a = S(3.0 * p.expansion);
  M3<S> tau = M3<S>::Zero();
  const double phiv = value_of(phi);
  if (phiv < 1.0) {
    const M3<S> b = F * F.transpose();
    const S jm23 = pow(J, -2.0 / 3.0);
    const S trb = (b(0, 0) + b(1, 1) + b(2, 2)) / S(3.0);
    M3<S> dev = b;
    for (int i = 0; i < 3; ++i) dev(i, i) -= trb;
    const M3<S> ts = (J * (up_s - three_a * dth * upp_s)) * I + (S(p.shear_modulus) * ef * jm23) * dev;
    tau += (S(1.0) - phi) * ts;
  }
  if (phiv > 0.0) {
    const M3<S> bd = dF * dF.transpose();
    const M3<S> bdi = inv3<S>(bd, det3<S>(bd));
    M3<S> d = (I - bdi) / S(2.0 * dt);
    const S trd = (d(0, 0) + d(1, 1) + d(2, 2)) / S(3.0);
    for (int i = 0; i < 3; ++i) d(i, i) -= trd;
    const M3<S> tl = (J * (up_l - three_a * dth * upp_l)) * I + (S(2.0) * viscosity_of(p, theta) * J) * d;
    tau += phi * tl;
  }
  upp_blend = (S(1.0) - phi) * upp_s + phi * upp_l;
  return tau;
}

template <class S>
void response(const MechanicsParameters& p, const LocalContext& c, const Eigen::Matrix<S, 13, 1>& z,
              Eigen::Matrix<S, 13, 1>& w) {
  using std::sqrt;
  M3<S> dF;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) dF(i, j) = z(3 * i + j);
  const S& theta = z(9);
  V3<S> G(z(10), z(11), z(12));
  const M3<S> Fn = c.F_n.template cast<S>();
  const M3<S> F = dF * Fn;
  const S J = det3<S>(F);
  const S Jd = det3<S>(dF);
  if (!(value_of(Jd) > 0.0) || !(value_of(J) > 0.0))
    throw Error("OTM mechanics: det ΔF or det F is not positive (inverted material point)",
                ErrorKind::physics);
  const M3<S> dFi = inv3<S>(dF, Jd);
  const double Jn = c.F_n.determinant();
  const double V0 = c.volume_n / Jn;
  S upp;
  const M3<S> tau = tau_of<S>(p, F, dF, J, theta, c.dt, upp);
  M3<S> P = S(V0) * (tau * dFi.transpose());
  if (c.surface) {
    const V3<S> n0 = c.normal_n.template cast<S>();
    const V3<S> v = dFi.transpose() * n0;
    const S nv = sqrt(v.dot(v));
    const V3<S> m = v / nv;
    const S a = Jd * nv * S(c.area_n);
    const S g = gamma_of(p, theta);
    const M3<S> proj = M3<S>::Identity() - m * m.transpose();
    P += (g * a) * (proj * dFi.transpose());
  }
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) w(3 * i + j) = P(i, j);
  // Structural heating −3αΘ V ṗ (the form that belongs to an enthalpy with c_p, docs/theory.md): with
  // p ≈ −U''(J)(J − J_f(Θ)), ṗ ≈ −U''(J̇ − J_f'(Θ) Θ̇); J_f' from J(J² − 1) = e(J² + 1), e = 3α(Θ − Θ₀).
  S jdot = J - S(Jn);
  if (std::isfinite(c.theta_n)) {
    const S e = S(3.0 * p.expansion) * (theta - S(p.reference_temperature));
    const S djf = S(3.0 * p.expansion) * (J * J + S(1.0)) / (S(3.0) * J * J - S(1.0) - S(2.0) * e * J);
    jdot -= djf * (theta - S(c.theta_n));
  }
  w(9) = S(V0 * 3.0 * p.expansion / c.dt) * theta * upp * jdot;
  if (c.conductivity) {
    double k0, k1;
    table_value_slope(*c.conductivity, value_of(theta), k0, k1);
    const S k = lift(theta, k0, k1);
    const V3<S> q = (S(c.volume_n) * Jd * k) * (dFi * (dFi.transpose() * G));
    w(10) = q(0);
    w(11) = q(1);
    w(12) = q(2);
  } else {
    w(10) = w(11) = w(12) = S(0.0);
  }
}

}  // namespace

void PointMechanics::resize(std::size_t n) {
  F.assign(n, Eigen::Matrix3d::Identity());
  initial_volume.assign(n, 0.0);
  surface.assign(n, 0);
  area.assign(n, 0.0);
  normal.assign(n, Eigen::Vector3d::Zero());
  cauchy.assign(n, Eigen::Matrix3d::Zero());
}

MechanicsParameters mechanics_parameters(const material::Material& m) {
  // The fields the model needs: an error, not a silent default, when the material leaves one at 0.
  for (const auto& [value, field] : {std::pair{m.liquid_viscosity, "liquid_viscosity (Pa s)"},
                                     std::pair{m.thermal_expansion, "thermal_expansion (1/K)"},
                                     std::pair{m.surface_tension, "surface_tension (N/m)"}})
    if (!(value > 0.0))
      throw Error(
          "OTM mechanics: material '" + m.name + "' has no " + field +
          "; the thermo-mechanical model needs a positive value (docs/extending.md, \"Adding a material\")");
  MechanicsParameters p;
  const double E = m.youngs_modulus(m.reference_temperature);
  const double nu = m.poisson_ratio;
  p.shear_modulus = E / (2.0 * (1.0 + nu));
  p.bulk_modulus = E / (3.0 * (1.0 - 2.0 * nu));
  p.liquid_bulk_modulus = p.bulk_modulus;
  p.viscosity = m.liquid_viscosity;
  p.expansion = m.thermal_expansion;
  p.reference_temperature = m.reference_temperature;
  if (!m.youngs_modulus.is_constant() && !m.youngs_modulus.x().empty()) {
    std::vector<double> f(m.youngs_modulus.y());
    for (double& v : f) v /= E;
    p.modulus_factor = material::Table(m.youngs_modulus.x(), f, m.name + " E/E0");
  }
  if (m.liquid_viscosity_activation > 0.0) {
    p.viscosity_activation = m.liquid_viscosity_activation;
    p.viscosity_temperature = m.melting_temperature;
  }
  p.solidus = m.melting_temperature - 0.5 * m.melting_interval;
  p.liquidus = m.melting_temperature + 0.5 * m.melting_interval;
  p.surface_tension = m.surface_tension;
  p.surface_tension_slope = m.surface_tension_slope;
  p.surface_tension_temperature = m.melting_temperature;
  return p;
}

double liquid_fraction(const MechanicsParameters& p, double theta) { return phi_of<double>(p, theta); }
double surface_tension(const MechanicsParameters& p, double theta) { return gamma_of<double>(p, theta); }
double shear_modulus(const MechanicsParameters& p, double theta) {
  return p.shear_modulus * modulus_factor_of<double>(p, theta);
}
double viscosity(const MechanicsParameters& p, double theta) { return viscosity_of<double>(p, theta); }

LocalVector local_variables(const Eigen::Matrix3d& dF, double theta, const Eigen::Vector3d& G) {
  LocalVector z;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) z(3 * i + j) = dF(i, j);
  z(9) = theta;
  z.segment<3>(10) = G;
  return z;
}

void local_response(const MechanicsParameters& p, const LocalContext& c, const LocalVector& z, LocalVector& w,
                    LocalMatrix* D) {
  if (!D) {
    response<double>(p, c, z, w);
    return;
  }
  Eigen::Matrix<AD, 13, 1> wa;
  response<AD>(p, c, seeded(z), wa);
  split(wa, w, *D);
}

Eigen::Matrix3d kirchhoff_stress(const MechanicsParameters& p, const Eigen::Matrix3d& F_n,
                                 const Eigen::Matrix3d& dF, double theta, double dt) {
  const Eigen::Matrix3d F = dF * F_n;
  double upp = 0.0;
  return tau_of<double>(p, F, dF, F.determinant(), theta, dt, upp);
}

double free_expansion_volume_ratio(double alpha, double delta_theta) {
  const double e = 3.0 * alpha * delta_theta;
  double J = 1.0 + e;
  for (int it = 0; it < 50; ++it) {
    const double f = J * (J * J - 1.0) - e * (J * J + 1.0);
    const double df = 3.0 * J * J - 1.0 - 2.0 * e * J;
    const double dJ = f / df;
    J -= dJ;
    if (std::abs(dJ) < 1e-16) break;
  }
  return J;
}

void table_value_slope(const material::Table& t, double x, double& value, double& slope) {
  value = t(x);
  slope = 0.0;
  const auto& xs = t.x();
  const auto& ys = t.y();
  if (xs.size() < 2 || x <= xs.front() || x >= xs.back()) return;
  const auto it = std::upper_bound(xs.begin(), xs.end(), x);
  const std::size_t i = static_cast<std::size_t>(it - xs.begin());
  slope = (ys[i] - ys[i - 1]) / (xs[i] - xs[i - 1]);
}

}  // namespace slmsim::otm
