// Topology changes of the thermo-mechanical OTM solver (tm_solver.hpp; docs/otm_mechanics.md): points
// that leave the body (vaporised, ejected as detached liquid, or outside their nodes' hull), the surface
// they expose, and the rebuild of the LME functions after a step (with the momentum shift and the local
// enthalpy remap of tm_remap.cpp) or on re-seeded lattice nodes. Units: SI.
#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>

#include "slmsim/core/error.hpp"
#include "slmsim/otm/tm_solver.hpp"

namespace slmsim::otm {

namespace {
Eigen::Vector3d to_eigen(const Vec3& v) { return {v.x, v.y, v.z}; }
}  // namespace

void ThermoMechanicalSolver::remove_vaporised_points(std::vector<Vec3>& momentum,
                                                     std::vector<double>& energy) {
  const double hv = material_.vaporised_enthalpy();
  if (!std::isfinite(hv)) return;
  for (std::size_t p = 0; p < d_.points.size(); ++p) {
    if (removed_[p] || material_.enthalpy(d_.points.temperature[p]) < hv) continue;
    take_out(p, momentum, energy, kVaporised);
    ++vaporised_count_;
  }
}

void ThermoMechanicalSolver::evaporate_mass(const std::vector<double>& mass_loss, std::vector<Vec3>& momentum,
                                            std::vector<double>& energy) {
  const double floor = settings_.surface_fluxes.removal_mass_fraction;
  bool changed = false;
  for (std::size_t p = 0; p < d_.points.size(); ++p) {
    if (removed_[p] || mass_loss[p] <= 0.0) continue;
    const double mp = d_.points.mass[p];
    const double dm = std::min(mass_loss[p], mp);
    if (mp - dm <= floor * initial_mass_[p]) {
      // The rest (mass and enthalpy) leaves as vapour too: the point is taken out.
      take_out(p, momentum, energy, kVaporised);
      ++vaporised_count_;
      changed = true;
      continue;
    }
    // The vapour ṁ a Δt takes its share N_a dm of each node's mass, with the enthalpy and momentum
    // that mass carries (its latent heat L_v dm has already left through the thermal residual).
    for (std::size_t k = sf_.offsets[p]; k < sf_.offsets[p + 1]; ++k) {
      const std::size_t a = sf_.nodes[k];
      const double dma = sf_.values[k] * dm;
      const double e = dma * material_.enthalpy(d_.nodes.temperature[a]);
      energy[a] -= e;
      momentum[a] -= dma * velocity_[a];
      ledger_.vaporised += e;
    }
    ledger_.evaporated_mass += dm;
    d_.points.volume[p] *= (mp - dm) / mp;  // density kept
    pm_.initial_volume[p] *= (mp - dm) / mp;
    d_.points.mass[p] = mp - dm;
    changed = true;
  }
  if (changed && !settings_.rebuild_shape_functions) update_masses();
}

void ThermoMechanicalSolver::eject_distant_points(std::vector<Vec3>& momentum, std::vector<double>& energy) {
  const std::vector<double> nearest = nearest_point_distances(d_.points.positions, removed_);
  const double limit = settings_.detach_distance * d_.spacing;
  for (std::size_t p = 0; p < d_.points.size(); ++p) {
    if (removed_[p] || !std::isfinite(nearest[p]) || nearest[p] <= limit ||
        liquid_fraction(mp_, d_.points.temperature[p]) <= 0.0)
      continue;
    take_out(p, momentum, energy, kEjected);
    ++ejected_count_;
  }
}

void ThermoMechanicalSolver::take_out(std::size_t p, std::vector<Vec3>& momentum, std::vector<double>& energy,
                                      std::uint8_t cause) {
  removed_[p] = cause;
  double& booked_energy = cause == kEjected ? ledger_.ejected : ledger_.vaporised;
  double& booked_mass = cause == kEjected ? ledger_.ejected_mass : ledger_.vaporised_mass;
  removed_now_.push_back(d_.points.positions[p]);
  const double mp = d_.points.mass[p];
  for (std::size_t k = sf_.offsets[p]; k < sf_.offsets[p + 1]; ++k) {
    const std::size_t a = sf_.nodes[k];
    const double dm = sf_.values[k] * mp;  // Σ_a N_a = 1: exactly m_p in all
    const double e = dm * material_.enthalpy(d_.nodes.temperature[a]);
    energy[a] -= e;
    momentum[a] -= dm * velocity_[a];
    booked_energy += e;
  }
  booked_mass += mp;
  if (!pm_.surface.empty()) {
    pm_.surface[p] = 0;
    pm_.area[p] = 0.0;
  }
}

void ThermoMechanicalSolver::extend_surface() {
  if (pm_.surface.empty() || surface_spacing_ <= 0.0) return;  // no surface model (detect_surface not called)
  std::vector<Vec3> x;
  std::vector<double> v;
  std::vector<std::size_t> id;
  for (std::size_t p = 0; p < d_.points.size(); ++p)
    if (!removed_[p]) {
      x.push_back(d_.points.positions[p]);
      v.push_back(d_.points.volume[p]);
      id.push_back(p);
    }
  const SurfacePoints sp = otm::detect_surface(x, v, surface_spacing_, surface_settings_, 0.0);
  // Only points next to a point removed in this step are newly exposed (elsewhere the detection on
  // the deformed points could flag interior points that are not on the surface).
  const double r = surface_settings_.radius_factor * surface_spacing_;
  for (std::size_t k = 0; k < id.size(); ++k) {
    const std::size_t p = id[k];
    if (!sp.surface[k] || pm_.surface[p]) continue;
    const bool near = std::any_of(removed_now_.begin(), removed_now_.end(),
                                  [&](const Vec3& y) { return norm2(y - x[k]) <= r * r; });
    if (!near) continue;
    pm_.surface[p] = 1;
    pm_.normal[p] = sp.normal[k];
    pm_.area[p] = surface_area_scale_ * v[k] / surface_spacing_;
  }
}

void ThermoMechanicalSolver::rebuild_and_remap(std::vector<Vec3> momentum, std::vector<double> energy) {
  const std::size_t np = d_.points.size();
  const double h = d_.spacing;
  const bool thermal = nd_ == 4;
  const bool reseed_on_failure = settings_.reseed == NodeReseeding::on_failure;
  bool reseed = settings_.reseed == NodeReseeding::every_step;
  std::vector<std::size_t> failed;
  ShapeFunctions sf;
  if (!reseed) {
    sf = build_shape_functions(d_.points.positions, d_.nodes.positions, h, settings_.lme, removed_,
                               settings_.eject_detached || reseed_on_failure ? &failed : nullptr);
    if (!failed.empty() && reseed_on_failure) {
      reseed = true;  // the lattice nodes around the points contain every point: nothing to eject
      failed.clear();
    }
  }
  if (!failed.empty()) {
    // Points outside the hull of their nodes (TmSettings::eject_detached): liquid ones, a few at a
    // time, leave the body with their share of the nodes' mass, enthalpy and momentum (old N_a).
    const std::size_t limit = std::max<std::size_t>(1, np / 100);
    for (const std::size_t p : failed) {
      const Vec3& x = d_.points.positions[p];
      const double th = d_.points.temperature[p];
      if (failed.size() > limit || liquid_fraction(mp_, th) <= 0.0)
        throw Error(
            fmt::format("LME: point {} at ({:g}, {:g}, {:g}) m (Θ = {:g} K) is outside the convex hull of "
                        "its nodes; {} point(s) at once (at most {} liquid ones are ejected)",
                        p, x.x, x.y, x.z, th, failed.size(), limit),
            ErrorKind::physics);
    }
    for (const std::size_t p : failed) take_out(p, momentum, energy, kEjected);
    ejected_count_ += failed.size();
    sf = build_shape_functions(d_.points.positions, d_.nodes.positions, h, settings_.lme, removed_);
  }
  // Totals before the rebuild: momentum of the free nodes; the points' specific enthalpies on the old
  // LME functions (what the local enthalpy remap conserves point by point).
  Vec3 p_old{0, 0, 0};
  for (std::size_t a = 0; a < d_.nodes.size(); ++a)
    if (!fixed_u_[a]) p_old += momentum[a];
  const std::vector<double> h_old = thermal ? point_enthalpies() : std::vector<double>{};
  sf_ = reseed ? reseed_nodes() : std::move(sf);
  invalidate_assembly_cache();
  update_masses();
  // Nodal velocities and temperatures are kept (or projected, after a re-seeding). The total momentum
  // of the free nodes is restored by a uniform velocity shift (bounded even where a node's mass drops
  // sharply, unlike v = p_a/M_a'); the enthalpy by the local remap of tm_remap.cpp.
  const std::size_t nn = d_.nodes.size();
  Vec3 p_new{0, 0, 0};
  double m_u = 0.0;
  for (std::size_t a = 0; a < nn; ++a)
    if (!fixed_u_[a]) {
      p_new += mass_[a] * velocity_[a];
      m_u += mass_[a];
    }
  if (m_u > 0.0) {
    const Vec3 dv = (p_old - p_new) / m_u;
    for (std::size_t a = 0; a < nn; ++a)
      if (!fixed_u_[a] && mass_[a] > 0.0) velocity_[a] += dv;
  }
  if (thermal) remap_enthalpy(h_old);
  for (std::size_t p = 0; p < np; ++p)
    if (!removed_[p]) d_.points.temperature[p] = sf_.interpolate(p, d_.nodes.temperature);
}

ShapeFunctions ThermoMechanicalSolver::reseed_nodes() {
  const std::size_t np = d_.points.size(), nn = d_.nodes.size();
  const double h = d_.spacing;
  // 1. Velocity, velocity gradient, temperature and its gradient at each point on the current
  //    configuration, from the old LME data: the gradients ∇N_a are those of the step start, so with
  //    F_r = Σ_a x_a ⊗ ∇N_a (the step's ΔF; I without a step) an affine field v_a = c + B x_a gives
  //    Σ_a v_a ⊗ ∇N_a = B F_r, i.e. L = (Σ v_a ⊗ ∇N_a) F_r⁻¹ = B exactly; likewise ∇Θ = F_r⁻ᵀ Σ Θ_a ∇N_a.
  std::vector<Eigen::Vector3d> vp(np, Eigen::Vector3d::Zero()), gp(np, Eigen::Vector3d::Zero());
  std::vector<Eigen::Matrix3d> lp(np, Eigen::Matrix3d::Zero());
  std::vector<double> tp(np, 0.0);
  for (std::size_t p = 0; p < np; ++p) {
    if (removed_[p]) continue;
    Eigen::Matrix3d fr = Eigen::Matrix3d::Zero(), lg = Eigen::Matrix3d::Zero();
    Eigen::Vector3d g = Eigen::Vector3d::Zero(), v = Eigen::Vector3d::Zero();
    double th = 0.0;
    for (std::size_t k = sf_.offsets[p]; k < sf_.offsets[p + 1]; ++k) {
      const std::size_t a = sf_.nodes[k];
      const double N = sf_.values[k];
      const Eigen::Vector3d dn = to_eigen(sf_.gradients[k]), va = to_eigen(velocity_[a]);
      fr += to_eigen(d_.nodes.positions[a]) * dn.transpose();
      lg += va * dn.transpose();
      g += d_.nodes.temperature[a] * dn;
      v += N * va;
      th += N * d_.nodes.temperature[a];
    }
    const Eigen::Matrix3d fi = fr.inverse();
    vp[p] = v;
    lp[p] = lg * fi;
    tp[p] = th;
    gp[p] = fi.transpose() * g;
  }
  // 2. The new node set: the Dirichlet nodes as they are, then the lattice nodes around the points
  //    (those that coincide with a kept node left out).
  const auto key = [&](const Vec3& x) {
    std::array<std::int64_t, 3> k{};
    for (int i = 0; i < 3; ++i) k[i] = std::llround((x[i] - d_.origin[i]) / h);
    return k;
  };
  const auto on_lattice = [&](const Vec3& x, const std::array<std::int64_t, 3>& k) {
    for (int i = 0; i < 3; ++i)
      if (std::abs(x[i] - (d_.origin[i] + static_cast<double>(k[i]) * h)) > 1e-9 * h) return false;
    return true;
  };
  Nodes nodes;
  std::vector<Vec3> velocity;
  std::vector<std::uint8_t> fixed_u, fixed_t;
  std::vector<double> fixed_value;
  std::vector<std::array<std::int64_t, 3>> kept_keys;
  for (std::size_t a = 0; a < nn; ++a) {
    if (!fixed_u_[a] && !fixed_t_[a]) continue;
    nodes.positions.push_back(d_.nodes.positions[a]);
    nodes.reference_positions.push_back(d_.nodes.reference_positions[a]);
    nodes.temperature.push_back(d_.nodes.temperature[a]);
    nodes.fixed.push_back(fixed_t_[a]);
    velocity.push_back(velocity_[a]);
    fixed_u.push_back(fixed_u_[a]);
    fixed_t.push_back(fixed_t_[a]);
    fixed_value.push_back(fixed_value_t_[a]);
    if (on_lattice(d_.nodes.positions[a], key(d_.nodes.positions[a])))
      kept_keys.push_back(key(d_.nodes.positions[a]));
  }
  std::sort(kept_keys.begin(), kept_keys.end());
  const std::size_t kept = nodes.positions.size();
  for (const Vec3& x :
       lattice_nodes_around(d_.points.positions, removed_, d_.origin, h, settings_.reseed_margin)) {
    if (std::binary_search(kept_keys.begin(), kept_keys.end(), key(x))) continue;
    nodes.positions.push_back(x);
    nodes.reference_positions.push_back(x);
    nodes.temperature.push_back(0.0);
    nodes.fixed.push_back(0);
    velocity.emplace_back(0.0, 0.0, 0.0);
    fixed_u.push_back(0);
    fixed_t.push_back(0);
    fixed_value.push_back(0.0);
  }
  // 3. LME functions on the new nodes and the affine mass-weighted projection onto them.
  ShapeFunctions sf = build_shape_functions(d_.points.positions, nodes.positions, h, settings_.lme, removed_);
  {
    // Lattice nodes outside every point's support (corners of margin cells far from their point)
    // would carry no mass: left out (a monotone renumbering, so the LME rows stay valid).
    std::vector<std::uint32_t> renumber(nodes.positions.size(), 0);
    std::vector<std::uint8_t> used(nodes.positions.size(), 0);
    for (const std::uint32_t b : sf.nodes) used[b] = 1;
    std::size_t n = 0;
    for (std::size_t b = 0; b < used.size(); ++b) {
      if (!used[b] && b >= kept) continue;
      renumber[b] = static_cast<std::uint32_t>(n);
      nodes.positions[n] = nodes.positions[b];
      nodes.reference_positions[n] = nodes.reference_positions[b];
      nodes.temperature[n] = nodes.temperature[b];
      nodes.fixed[n] = nodes.fixed[b];
      velocity[n] = velocity[b];
      fixed_u[n] = fixed_u[b];
      fixed_t[n] = fixed_t[b];
      fixed_value[n] = fixed_value[b];
      ++n;
    }
    nodes.resize(n);
    velocity.resize(n);
    fixed_u.resize(n);
    fixed_t.resize(n);
    fixed_value.resize(n);
    for (std::uint32_t& b : sf.nodes) b = renumber[b];
  }
  const std::size_t nb = nodes.positions.size();
  std::vector<double> m(nb, 0.0), t(nb, 0.0);
  std::vector<Eigen::Vector3d> q(nb, Eigen::Vector3d::Zero());
  for (std::size_t p = 0; p < np; ++p) {
    if (removed_[p]) continue;
    const Eigen::Vector3d xp = to_eigen(d_.points.positions[p]);
    for (std::size_t k = sf.offsets[p]; k < sf.offsets[p + 1]; ++k) {
      const std::size_t b = sf.nodes[k];
      const double w = sf.values[k] * d_.points.mass[p];
      const Eigen::Vector3d r = to_eigen(nodes.positions[b]) - xp;
      m[b] += w;
      q[b] += w * (vp[p] + lp[p] * r);
      t[b] += w * (tp[p] + gp[p].dot(r));
    }
  }
  for (std::size_t b = 0; b < nb; ++b) {
    if (m[b] <= 0.0) continue;  // a kept node outside every support keeps its state
    if (!fixed_u[b]) velocity[b] = Vec3{q[b](0), q[b](1), q[b](2)} / m[b];
    if (!fixed_t[b]) nodes.temperature[b] = t[b] / m[b];
  }
  for (std::size_t b = 0; b < kept; ++b)
    if (fixed_t[b]) nodes.temperature[b] = fixed_value[b];
  d_.nodes = std::move(nodes);
  velocity_ = std::move(velocity);
  fixed_u_ = std::move(fixed_u);
  fixed_t_ = std::move(fixed_t);
  fixed_value_t_ = std::move(fixed_value);
  ++reseed_count_;
  return sf;
}

}  // namespace slmsim::otm
