#include "slmsim/otm/thermal_solver.hpp"

#include <fmt/format.h>

#include <Eigen/IterativeLinearSolvers>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>
#include <tuple>
#include <utility>

#include "slmsim/core/error.hpp"

namespace slmsim::otm {

namespace {

/// Conjugate gradients on the symmetric tangent with the given preconditioner.
template <class Preconditioner, class Matrix>
Eigen::VectorXd solve_cg(const Matrix& a, const Eigen::VectorXd& rhs, double tolerance) {
  Eigen::ConjugateGradient<Matrix, Eigen::Lower | Eigen::Upper, Preconditioner> cg;
  cg.setTolerance(tolerance);
  cg.setMaxIterations(10000);
  cg.compute(a);
  Eigen::VectorXd x = cg.solve(rhs);
  if (cg.info() != Eigen::Success) throw Error("ThermalSolver: CG did not converge", ErrorKind::physics);
  return x;
}
double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}
}  // namespace

SurfaceQuadrature sphere_surface_quadrature(const Vec3& centre, double radius, std::size_t count) {
  require(count >= 1 && radius > 0.0, "sphere_surface_quadrature: need count ≥ 1 and radius > 0");
  SurfaceQuadrature s;
  const double golden = std::numbers::pi * (3.0 - std::sqrt(5.0));
  const double area = 4.0 * std::numbers::pi * radius * radius;
  for (std::size_t i = 0; i < count; ++i) {
    const double z = 1.0 - (2.0 * static_cast<double>(i) + 1.0) / static_cast<double>(count);
    const double rho = std::sqrt(std::max(0.0, 1.0 - z * z));
    const double phi = golden * static_cast<double>(i);
    const Vec3 n{rho * std::cos(phi), rho * std::sin(phi), z};
    s.points.push_back(centre + radius * n);
    s.normals.push_back(n);
    s.areas.push_back(area / static_cast<double>(count));
  }
  double sum = 0.0;
  for (double a : s.areas) sum += a;
  s.areas.back() += area - sum;
  return s;
}

ThermalSolver::ThermalSolver(Discretisation& d, const ShapeFunctions& shape,
                             const material::Material& material, const ThermalSettings& settings)
    : d_(d), sf_(shape), material_(material), settings_(settings) {
  require(sf_.size() == d_.points.size(),
          "ThermalSolver: shape functions and material points disagree in number");
  fixed_value_.assign(d_.nodes.size(), 0.0);
  for (std::size_t a = 0; a < d_.nodes.size(); ++a)
    if (d_.nodes.fixed[a]) fixed_value_[a] = d_.nodes.temperature[a];
  lumped_mass_.assign(d_.nodes.size(), 0.0);
  for (std::size_t p = 0; p < d_.points.size(); ++p)
    for (std::size_t e = sf_.offsets[p]; e < sf_.offsets[p + 1]; ++e)
      lumped_mass_[sf_.nodes[e]] += sf_.values[e] * d_.points.mass[p];
  moments_.assign(d_.points.size(), {0, 0, 0, 0, 0, 0});
  for (std::size_t p = 0; p < d_.points.size(); ++p) {
    auto& m = moments_[p];
    for (std::size_t e = sf_.offsets[p]; e < sf_.offsets[p + 1]; ++e) {
      const Vec3 dd = d_.nodes.positions[sf_.nodes[e]] - d_.points.positions[p];
      const double w = sf_.values[e];
      m[0] += w * dd.x * dd.x;
      m[1] += w * dd.y * dd.y;
      m[2] += w * dd.z * dd.z;
      m[3] += w * dd.x * dd.y;
      m[4] += w * dd.x * dd.z;
      m[5] += w * dd.y * dd.z;
    }
  }
  update_points(d_.nodes.temperature, d_.points.temperature);
  if (settings_.linear.backend == LinearBackend::petsc)
    petsc_ = make_petsc_solver(settings_.linear, LinearSystem::thermal, 1);
}

void ThermalSolver::fix_node(std::size_t a, double temperature) {
  require(a < d_.nodes.size(), "ThermalSolver::fix_node: node index out of range");
  require(time_ == 0.0, "ThermalSolver::fix_node: Dirichlet nodes must be set before the first step");
  d_.nodes.fixed[a] = 1;
  d_.nodes.temperature[a] = temperature;
  fixed_value_[a] = temperature;
  operators_dirty_ = true;
  update_points(d_.nodes.temperature, d_.points.temperature);
}

void ThermalSolver::set_surface(SurfaceQuadrature surface, const LmeParameters& lme) {
  surface_ = std::move(surface);
  surface_sf_ = build_shape_functions(surface_.points, d_.nodes.positions, d_.spacing, lme);
  has_surface_ = !surface_.points.empty();
}

void ThermalSolver::update_points(const std::vector<double>& theta, std::vector<double>& theta_p) const {
  theta_p.resize(d_.points.size());
  for (std::size_t p = 0; p < d_.points.size(); ++p) theta_p[p] = sf_.interpolate(p, theta);
}

double ThermalSolver::stored_energy() const {
  double s = 0.0;
  if (settings_.capacity == CapacityModel::consistent) {
    for (std::size_t p = 0; p < d_.points.size(); ++p)
      s += d_.points.mass[p] * material_.enthalpy(d_.points.temperature[p]);
  } else {
    for (std::size_t a = 0; a < d_.nodes.size(); ++a)
      s += lumped_mass_[a] * material_.enthalpy(d_.nodes.temperature[a]);
  }
  return s;
}

void ThermalSolver::build_operators() {
  const std::size_t nn = d_.nodes.size(), np = d_.points.size();
  free_index_.assign(nn, -1);
  free_.clear();
  for (std::size_t a = 0; a < nn; ++a)
    if (!d_.nodes.fixed[a]) {
      free_index_[a] = static_cast<std::ptrdiff_t>(free_.size());
      free_.push_back(a);
    }
  free32_.resize(nn);
  for (std::size_t a = 0; a < nn; ++a) free32_[a] = static_cast<std::int32_t>(free_index_[a]);
  // The sparse operators N_f and G_f (and their transposes, 96 bytes per shape-function entry) only
  // for the assembled tangents; the matrix-free path reads the shape functions directly.
  n_free_ = n_free_t_ = g_free_ = g_free_t_ = SpMatCol();
  if (!matrix_free()) build_sparse_operators();
  pattern_analysed_ = false;
  operators_dirty_ = false;
  distributed_ = parallel::size() > 1;
  if (distributed_) {
    std::vector<double> xyz(3 * nn);
    for (std::size_t a = 0; a < nn; ++a)
      for (int k = 0; k < 3; ++k) xyz[3 * a + static_cast<std::size_t>(k)] = d_.nodes.positions[a][k];
    node_part_ = parallel::Partition::slabs(xyz, parallel::size());
    free_part_ = node_part_.restricted(free_);
    node_mine_.resize(nn);
    for (std::size_t a = 0; a < nn; ++a) node_mine_[a] = node_part_.mine(a) ? 1 : 0;
    my_points_.clear();
    for (std::size_t p = 0; p < np; ++p) {
      bool any = false;
      for (std::size_t e = sf_.offsets[p]; e < sf_.offsets[p + 1]; ++e) any = any || node_mine_[sf_.nodes[e]];
      if (any) my_points_.push_back(static_cast<std::uint32_t>(p));
    }
  }
}

void ThermalSolver::build_sparse_operators() {
  const std::size_t np = d_.points.size();
  const auto nf = static_cast<Eigen::Index>(free_.size());
  std::vector<Eigen::Triplet<double>> tn, tg;
  tn.reserve(sf_.nodes.size());
  tg.reserve(3 * sf_.nodes.size());
  for (std::size_t p = 0; p < np; ++p)
    for (std::size_t e = sf_.offsets[p]; e < sf_.offsets[p + 1]; ++e) {
      const auto f = free_index_[sf_.nodes[e]];
      if (f < 0) continue;
      const auto row = static_cast<Eigen::Index>(p);
      tn.emplace_back(row, f, sf_.values[e]);
      for (int k = 0; k < 3; ++k) tg.emplace_back(3 * row + k, f, sf_.gradients[e][k]);
    }
  n_free_.resize(static_cast<Eigen::Index>(np), nf);
  n_free_.setFromTriplets(tn.begin(), tn.end());
  g_free_.resize(3 * static_cast<Eigen::Index>(np), nf);
  g_free_.setFromTriplets(tg.begin(), tg.end());
  n_free_t_ = SpMatCol(n_free_.transpose());
  g_free_t_ = SpMatCol(g_free_.transpose());
}

void ThermalSolver::conduction(const std::vector<double>& theta, const std::vector<double>& theta_p,
                               std::vector<double>& c, std::vector<double>& k_p) const {
  c.assign(d_.nodes.size(), 0.0);
  k_p.resize(d_.points.size());
  if (!distributed_) {
    conduction_points<false>(theta, theta_p, c, k_p);
    return;
  }
  for (std::size_t p = 0; p < d_.points.size(); ++p) k_p[p] = material_.conductivity(theta_p[p]);
  conduction_points<true>(theta, theta_p, c, k_p);
  node_part_.gather(c.data());
}

template <bool Distributed>
void ThermalSolver::conduction_points(const std::vector<double>& theta, const std::vector<double>& theta_p,
                                      std::vector<double>& c, std::vector<double>& k_p) const {
  const std::size_t np = Distributed ? my_points_.size() : d_.points.size();
  const double tau = settings_.stabilisation / (d_.spacing * d_.spacing);
  for (std::size_t q = 0; q < np; ++q) {
    const std::size_t p = Distributed ? my_points_[q] : q;
    Vec3 grad{0, 0, 0};
    for (std::size_t e = sf_.offsets[p]; e < sf_.offsets[p + 1]; ++e)
      grad += theta[sf_.nodes[e]] * sf_.gradients[e];
    if (!Distributed) k_p[p] = material_.conductivity(theta_p[p]);
    const Vec3 flux = (d_.points.volume[p] * k_p[p]) * grad;
    for (std::size_t e = sf_.offsets[p]; e < sf_.offsets[p + 1]; ++e)
      if (!Distributed || node_mine_[sf_.nodes[e]]) c[sf_.nodes[e]] += dot(sf_.gradients[e], flux);
    if (tau > 0.0) {
      // Stabilisation: ε_pa = Θ_a − Θ_p − ∇Θ_p·(x_a − x_p) (header comment).
      const double cp = tau * d_.points.volume[p] * k_p[p];
      double s = 0.0;
      Vec3 v{0, 0, 0};
      Vec3* dds = offset_buffer(sf_.neighbours(p));
      for (std::size_t e = sf_.offsets[p]; e < sf_.offsets[p + 1]; ++e) {
        const Vec3 dd = dds[e - sf_.offsets[p]] = offset(p, e);
        const double we = sf_.values[e] * (theta[sf_.nodes[e]] - theta_p[p] - dot(grad, dd));
        s += we;
        v += we * dd;
      }
      for (std::size_t e = sf_.offsets[p]; e < sf_.offsets[p + 1]; ++e) {
        if (Distributed && !node_mine_[sf_.nodes[e]]) continue;
        const double eps = theta[sf_.nodes[e]] - theta_p[p] - dot(grad, dds[e - sf_.offsets[p]]);
        c[sf_.nodes[e]] += cp * (sf_.values[e] * (eps - s) - dot(sf_.gradients[e], v));
      }
    }
  }
}

void ThermalSolver::set_stabilisation_coefficients(const std::vector<double>& k_p) {
  const double tau = settings_.stabilisation / (d_.spacing * d_.spacing);
  stab_c_.resize(d_.points.size());
  for (std::size_t p = 0; p < d_.points.size(); ++p) stab_c_[p] = tau * d_.points.volume[p] * k_p[p];
}

void ThermalSolver::stabilisation_diagonal(Eigen::VectorXd& diag) const {
  // S_bb = c_p [N_b − N_b² − 2 N_b ∇N_b·d_b + ∇N_bᵀ J_p ∇N_b] (Σ_a N_a d_pa = 0).
  for (std::size_t p = 0; p < d_.points.size(); ++p) {
    const auto& m = moments_[p];
    for (std::size_t e = sf_.offsets[p]; e < sf_.offsets[p + 1]; ++e) {
      const std::int32_t f = free32_[sf_.nodes[e]];
      if (f < 0) continue;
      const Vec3 dd = offset(p, e);
      const Vec3 gr = sf_.gradients[e];
      const double n = sf_.values[e];
      const double jgg = m[0] * gr.x * gr.x + m[1] * gr.y * gr.y + m[2] * gr.z * gr.z +
                         2.0 * (m[3] * gr.x * gr.y + m[4] * gr.x * gr.z + m[5] * gr.y * gr.z);
      diag[f] += stab_c_[p] * (n - n * n - 2.0 * n * dot(gr, dd) + jgg);
    }
  }
}

double ThermalSolver::residual(const std::vector<double>& theta, std::vector<double>& theta_p, double dt,
                               std::span<const double> power, std::span<const double> flux,
                               std::vector<double>& r, std::vector<double>& k_p) const {
  const std::size_t np = d_.points.size(), nn = d_.nodes.size();
  update_points(theta, theta_p);
  const double th = settings_.scheme == TimeScheme::backward_euler ? 1.0 : 0.5;
  conduction(theta, theta_p, r, k_p);
  for (std::size_t a = 0; a < nn; ++a) {
    r[a] *= th;
    if (th < 1.0 && old_conduction_valid_) r[a] += (1.0 - th) * old_conduction_[a];
  }
  if (settings_.capacity == CapacityModel::consistent) {
    for (std::size_t p = 0; p < np; ++p) {
      double q = (d_.points.mass[p] * material_.enthalpy(theta_p[p]) - old_energy_[p]) / dt;
      if (!power.empty()) q -= power[p];
      for (std::size_t e = sf_.offsets[p]; e < sf_.offsets[p + 1]; ++e) r[sf_.nodes[e]] += sf_.values[e] * q;
    }
  } else {
    for (std::size_t a = 0; a < nn; ++a)
      r[a] += (lumped_mass_[a] * material_.enthalpy(theta[a]) - old_energy_[a]) / dt;
    if (!power.empty())
      for (std::size_t p = 0; p < np; ++p)
        for (std::size_t e = sf_.offsets[p]; e < sf_.offsets[p + 1]; ++e)
          r[sf_.nodes[e]] -= sf_.values[e] * power[p];
  }
  if (!flux.empty())
    for (std::size_t s = 0; s < surface_sf_.size(); ++s) {
      const double q = flux[s] * surface_.areas[s];
      for (std::size_t e = surface_sf_.offsets[s]; e < surface_sf_.offsets[s + 1]; ++e)
        r[surface_sf_.nodes[e]] -= surface_sf_.values[e] * q;
    }
  double m = 0.0;
  for (std::size_t a : free_) m = std::max(m, std::fabs(r[a]));
  return m;
}

void ThermalSolver::assemble_tangent(const std::vector<double>& theta, const std::vector<double>& theta_p,
                                     const std::vector<double>& k_p, double dt) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::size_t np = d_.points.size();
  const double th = settings_.scheme == TimeScheme::backward_euler ? 1.0 : 0.5;
  const auto& capp = material_.apparent_heat_capacity();
  Eigen::VectorXd wk(3 * static_cast<Eigen::Index>(np));
  for (std::size_t p = 0; p < np; ++p)
    for (int k = 0; k < 3; ++k) wk[static_cast<Eigen::Index>(3 * p + k)] = th * d_.points.volume[p] * k_p[p];
  SpMatCol a = g_free_t_ * (wk.asDiagonal() * g_free_);
  if (settings_.capacity == CapacityModel::consistent) {
    Eigen::VectorXd wc(static_cast<Eigen::Index>(np));
    for (std::size_t p = 0; p < np; ++p)
      wc[static_cast<Eigen::Index>(p)] = d_.points.mass[p] * capp(theta_p[p]) / dt;
    a += SpMatCol(n_free_t_ * (wc.asDiagonal() * n_free_));
  } else {
    for (std::size_t f = 0; f < free_.size(); ++f) {
      const std::size_t n = free_[f];
      a.coeffRef(static_cast<Eigen::Index>(f), static_cast<Eigen::Index>(f)) +=
          lumped_mass_[n] * capp(theta[n]) / dt;
    }
  }
  if (settings_.stabilisation > 0.0) {
    // S_bc = c_p [N_b δ_bc − N_b N_c − N_b ∇N_c·d_b − N_c ∇N_b·d_c + ∇N_bᵀ J_p ∇N_c] (free b, c).
    set_stabilisation_coefficients(k_p);
    std::vector<Eigen::Triplet<double>> ts;
    for (std::size_t p = 0; p < np; ++p) {
      const auto& m = moments_[p];
      const double cp = th * stab_c_[p];
      for (std::size_t e = sf_.offsets[p]; e < sf_.offsets[p + 1]; ++e) {
        const auto fb = free_index_[sf_.nodes[e]];
        if (fb < 0) continue;
        const Vec3 db = d_.nodes.positions[sf_.nodes[e]] - d_.points.positions[p];
        const Vec3 gb = sf_.gradients[e];
        const Vec3 jgb{m[0] * gb.x + m[3] * gb.y + m[4] * gb.z, m[3] * gb.x + m[1] * gb.y + m[5] * gb.z,
                       m[4] * gb.x + m[5] * gb.y + m[2] * gb.z};
        const double nb = sf_.values[e];
        for (std::size_t g = sf_.offsets[p]; g < sf_.offsets[p + 1]; ++g) {
          const auto fc = free_index_[sf_.nodes[g]];
          if (fc < 0) continue;
          const Vec3 dc = d_.nodes.positions[sf_.nodes[g]] - d_.points.positions[p];
          const double nc = sf_.values[g];
          double v =
              -nb * nc - nb * dot(sf_.gradients[g], db) - nc * dot(gb, dc) + dot(jgb, sf_.gradients[g]);
          if (e == g) v += nb;
          ts.emplace_back(fb, fc, cp * v);
        }
      }
    }
    SpMatCol sm(a.rows(), a.cols());
    sm.setFromTriplets(ts.begin(), ts.end());
    a += sm;
  }
  if (tangent_.nonZeros() != a.nonZeros()) pattern_analysed_ = false;
  tangent_.swap(a);
  tangent_.makeCompressed();
  assembly_seconds_ += seconds_since(t0);
}

void ThermalSolver::prepare_matrix_free(const std::vector<double>& theta, const std::vector<double>& theta_p,
                                        const std::vector<double>& k_p, double dt) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::size_t np = d_.points.size(), nf = free_.size();
  const double th = settings_.scheme == TimeScheme::backward_euler ? 1.0 : 0.5;
  const auto& capp = material_.apparent_heat_capacity();
  mf_wk_.resize(3 * static_cast<Eigen::Index>(np));
  for (std::size_t p = 0; p < np; ++p)
    for (int k = 0; k < 3; ++k)
      mf_wk_[static_cast<Eigen::Index>(3 * p + k)] = th * d_.points.volume[p] * k_p[p];
  mf_precond_.setZero(static_cast<Eigen::Index>(nf));
  // diag(Gᵀ W G) and the capacity diagonal, in point order per node (each node's sum in the order of
  // the rows 3p + k of G).
  for (std::size_t p = 0; p < np; ++p)
    for (std::size_t e = sf_.offsets[p]; e < sf_.offsets[p + 1]; ++e) {
      const std::int32_t f = free32_[sf_.nodes[e]];
      if (f < 0) continue;
      for (int k = 0; k < 3; ++k) {
        const double g = sf_.gradients[e][k];
        mf_precond_[f] += mf_wk_[static_cast<Eigen::Index>(3 * p) + k] * g * g;
      }
    }
  if (settings_.capacity == CapacityModel::consistent) {
    mf_wc_.resize(static_cast<Eigen::Index>(np));
    for (std::size_t p = 0; p < np; ++p)
      mf_wc_[static_cast<Eigen::Index>(p)] = d_.points.mass[p] * capp(theta_p[p]) / dt;
    for (std::size_t p = 0; p < np; ++p)
      for (std::size_t e = sf_.offsets[p]; e < sf_.offsets[p + 1]; ++e) {
        const std::int32_t f = free32_[sf_.nodes[e]];
        if (f < 0) continue;
        const double n = sf_.values[e];
        mf_precond_[f] += mf_wc_[static_cast<Eigen::Index>(p)] * n * n;
      }
    mf_diag_cap_.resize(0);
  } else {
    mf_diag_cap_.resize(static_cast<Eigen::Index>(nf));
    for (std::size_t f = 0; f < nf; ++f)
      mf_diag_cap_[static_cast<Eigen::Index>(f)] = lumped_mass_[free_[f]] * capp(theta[free_[f]]) / dt;
    mf_precond_ += mf_diag_cap_;
  }
  if (settings_.stabilisation > 0.0) {
    set_stabilisation_coefficients(k_p);
    for (double& c : stab_c_) c *= th;
    stabilisation_diagonal(mf_precond_);
  }
  mf_precond_ = mf_precond_.cwiseInverse();
  assembly_seconds_ += seconds_since(t0);
}

void ThermalSolver::apply_matrix_free(const Eigen::VectorXd& x, Eigen::VectorXd& y) const {
  y.setZero(x.size());
  if (distributed_) {
    apply_points<true>(x, y);
    free_part_.gather(y.data());
  } else {
    apply_points<false>(x, y);
  }
  if (mf_diag_cap_.size() != 0) y.array() += mf_diag_cap_.array() * x.array();
}

template <bool Distributed>
void ThermalSolver::apply_points(const Eigen::VectorXd& x, Eigen::VectorXd& y) const {
  // One fused gather–scatter per point (serial, fixed order): conduction θ V k ∇N_a·∇x_p, the
  // consistent capacity N_a (m c/Δt) x_p and the stabilisation c_p [N_a ε_pa − ∇N_a·(m_p − J_p ∇x_p)]
  // with m_p = Σ_b N_b x_b d_pb (Σ_b N_b ε_pb = 0 by linear reproduction; the tangent uses it).
  // Distributed: only this rank's points and rows (the caller gathers the others).
  const bool stab = settings_.stabilisation > 0.0;
  const bool consistent = mf_diag_cap_.size() == 0;
  const std::size_t np = Distributed ? my_points_.size() : d_.points.size();
  for (std::size_t q = 0; q < np; ++q) {
    const std::size_t p = Distributed ? my_points_[q] : q;
    const std::size_t e0 = sf_.offsets[p], e1 = sf_.offsets[p + 1];
    double xv = 0.0;
    Vec3 g{0, 0, 0}, m{0, 0, 0};
    Vec3* dds = offset_buffer(e1 - e0);
    for (std::size_t e = e0; e < e1; ++e) {
      const std::int32_t f = free32_[sf_.nodes[e]];
      if (f < 0) continue;
      const double xe = x[f];
      const double nx = sf_.values[e] * xe;
      xv += nx;
      g += xe * sf_.gradients[e];
      const Vec3 dd = dds[e - e0] = offset(p, e);
      m += nx * dd;
    }
    const auto pi = static_cast<Eigen::Index>(p);
    Vec3 flux = mf_wk_[3 * pi] * g;
    const double cs = stab ? stab_c_[p] : 0.0;
    if (stab) {
      const auto& J = moments_[p];
      const Vec3 jg{J[0] * g.x + J[3] * g.y + J[4] * g.z, J[3] * g.x + J[1] * g.y + J[5] * g.z,
                    J[4] * g.x + J[5] * g.y + J[2] * g.z};
      flux -= cs * (m - jg);
    }
    const double cap = consistent ? mf_wc_[pi] * xv : 0.0;
    for (std::size_t e = e0; e < e1; ++e) {
      const std::int32_t f = free32_[sf_.nodes[e]];
      if (f < 0 || (Distributed && !node_mine_[sf_.nodes[e]])) continue;
      double v = dot(sf_.gradients[e], flux) + sf_.values[e] * cap;
      if (stab) v += cs * sf_.values[e] * (x[f] - xv - dot(g, dds[e - e0]));
      y[f] += v;
    }
  }
}

void ThermalSolver::solve(const Eigen::VectorXd& rhs, Eigen::VectorXd& x) {
  const auto t0 = std::chrono::steady_clock::now();
  if (settings_.linear.backend == LinearBackend::petsc) {
    if (!petsc_) petsc_ = make_petsc_solver(settings_.linear, LinearSystem::thermal, 1);
    const std::size_t before = petsc_->stats().iterations;
    if (!petsc_->solve(tangent_, rhs, x, pattern_analysed_))
      throw Error(fmt::format("ThermalSolver: the linear solve ({}) did not converge", petsc_->describe()),
                  ErrorKind::physics);
    pattern_analysed_ = true;
    linear_iterations_ += static_cast<int>(petsc_->stats().iterations - before);
    solve_seconds_ += seconds_since(t0);
    return;
  }
  switch (settings_.linear_solver) {
    case LinearSolverKind::matrix_free: {
      // Jacobi-preconditioned conjugate gradients (deterministic: fixed-order reductions).
      const Eigen::Index n = rhs.size();
      x.setZero(n);
      Eigen::VectorXd r = rhs, z = mf_precond_.cwiseProduct(r), p = z, ap(n);
      double rz = r.dot(z);
      const double bnorm = rhs.norm();
      if (bnorm == 0.0) break;
      int it = 0;
      for (; it < settings_.max_cg_iterations; ++it) {
        if (r.norm() <= settings_.cg_tolerance * bnorm) break;
        apply_matrix_free(p, ap);
        const double alpha = rz / p.dot(ap);
        x += alpha * p;
        r -= alpha * ap;
        z = mf_precond_.cwiseProduct(r);
        const double rz_new = r.dot(z);
        p = z + (rz_new / rz) * p;
        rz = rz_new;
      }
      linear_iterations_ += it;
      if (it == settings_.max_cg_iterations)
        throw Error("ThermalSolver: CG did not converge", ErrorKind::physics);
      break;
    }
    case LinearSolverKind::direct: {
      if (!pattern_analysed_) {
        ldlt_.analyzePattern(tangent_);
        pattern_analysed_ = true;
      }
      ldlt_.factorize(tangent_);
      if (ldlt_.info() != Eigen::Success)
        throw Error("ThermalSolver: LDLT factorisation failed", ErrorKind::physics);
      x = ldlt_.solve(rhs);
      break;
    }
    case LinearSolverKind::cg_diagonal:
      x = solve_cg<Eigen::DiagonalPreconditioner<double>>(tangent_, rhs, settings_.cg_tolerance);
      break;
    case LinearSolverKind::cg_incomplete_cholesky:
      x = solve_cg<Eigen::IncompleteCholesky<double>>(tangent_, rhs, settings_.cg_tolerance);
      break;
  }
  solve_seconds_ += seconds_since(t0);
}

StepReport ThermalSolver::step(double dt, std::span<const double> power, std::span<const double> flux) {
  require(dt > 0.0, "ThermalSolver::step: dt must be positive");
  require(power.empty() || power.size() == d_.points.size(),
          "ThermalSolver::step: one power per material point");
  require(flux.empty() || (has_surface_ && flux.size() == surface_.points.size()),
          "ThermalSolver::step: one flux per surface point (and a surface set)");
  assembly_seconds_ = solve_seconds_ = 0.0;
  if (operators_dirty_) build_operators();
  auto& theta = d_.nodes.temperature;
  auto& theta_p = d_.points.temperature;
  for (std::size_t a = 0; a < theta.size(); ++a)
    if (d_.nodes.fixed[a]) theta[a] = fixed_value_[a];
  update_points(theta, theta_p);
  const double s_old = stored_energy();
  if (time_ == 0.0 && ledger_.stored == 0.0 && ledger_.absorbed == 0.0) ledger_.initial_stored = s_old;
  // Energies of step n.
  if (settings_.capacity == CapacityModel::consistent) {
    old_energy_.resize(d_.points.size());
    for (std::size_t p = 0; p < d_.points.size(); ++p)
      old_energy_[p] = d_.points.mass[p] * material_.enthalpy(theta_p[p]);
  } else {
    old_energy_.resize(d_.nodes.size());
    for (std::size_t a = 0; a < d_.nodes.size(); ++a)
      old_energy_[a] = lumped_mass_[a] * material_.enthalpy(theta[a]);
  }
  std::vector<double> k_p;
  if (settings_.scheme == TimeScheme::crank_nicolson && !old_conduction_valid_) {
    conduction(theta, theta_p, old_conduction_, k_p);
    old_conduction_valid_ = true;
  }
  std::vector<double> r(d_.nodes.size()), r_trial(d_.nodes.size()), theta_trial, theta_p_trial, k_trial;
  double rnorm = residual(theta, theta_p, dt, power, flux, r, k_p);
  // Energy scale of the step's residual test: the power put in (W).
  double power_scale = 0.0;
  for (double p : power) power_scale += std::fabs(p);
  for (std::size_t s = 0; s < flux.size(); ++s) power_scale += std::fabs(flux[s] * surface_.areas[s]);
  StepReport rep;
  Eigen::VectorXd rhs(static_cast<Eigen::Index>(free_.size())), dx;
  linear_iterations_ = 0;
  for (int it = 0; it < settings_.max_newton_iterations; ++it) {
    if (matrix_free())
      prepare_matrix_free(theta, theta_p, k_p, dt);
    else
      assemble_tangent(theta, theta_p, k_p, dt);
    for (std::size_t f = 0; f < free_.size(); ++f) rhs[static_cast<Eigen::Index>(f)] = -r[free_[f]];
    solve(rhs, dx);
    // Exact line search on φ(s) = Φ(Θ + s d): φ'(s) = R(Θ + s d)·d (header comment).
    const auto trial = [&](double len) {
      theta_trial = theta;
      for (std::size_t f = 0; f < free_.size(); ++f)
        theta_trial[free_[f]] += len * dx[static_cast<Eigen::Index>(f)];
      const double n = residual(theta_trial, theta_p_trial, dt, power, flux, r_trial, k_trial);
      ++rep.line_search_evaluations;
      double g = 0.0;
      for (std::size_t f = 0; f < free_.size(); ++f)
        g += r_trial[free_[f]] * dx[static_cast<Eigen::Index>(f)];
      return std::pair<double, double>{n, std::isfinite(n) ? g : std::numeric_limits<double>::infinity()};
    };
    double g0 = 0.0;
    for (std::size_t f = 0; f < free_.size(); ++f) g0 += r[free_[f]] * dx[static_cast<Eigen::Index>(f)];
    double step_len = 1.0;
    const double full = dx.size() ? dx.cwiseAbs().maxCoeff() : 0.0;
    auto [new_norm, g1] = trial(1.0);
    // No line search once the full correction is within the tolerance (φ' is round-off there).
    if (full > settings_.temperature_tolerance && g0 < 0.0 && g1 > 0.1 * -g0) {
      // Overshoot: bracket [0, 1] with φ'(0) < 0 < φ'(1); Illinois regula falsi on φ'.
      double a = 0.0, ga = g0, b = 1.0, gb = g1;
      if (!std::isfinite(gb)) {  // a NaN/inf state (far outside the tables): halve first
        while (!std::isfinite(gb) && b > 1e-6) {
          b *= 0.5;
          std::tie(new_norm, gb) = trial(b);
        }
      }
      int side = 0;
      for (int k = 0; k < 30 && std::fabs(gb) > 0.1 * -g0; ++k) {
        if (!(gb > 0.0)) break;  // bracket lost (non-convex k(Θ) part): take b
        double c = b - gb * (b - a) / (gb - ga);
        if (!(c > a && c < b)) c = 0.5 * (a + b);
        auto [nc, gc] = trial(c);
        if (gc > 0.0) {
          b = c;
          gb = gc;
          if (side == 1) ga *= 0.5;
          side = 1;
        } else {
          a = c;
          ga = gc;
          if (side == -1) gb *= 0.5;
          side = -1;
        }
        if (std::fabs(gc) <= 0.1 * -g0) {
          b = c;
          break;
        }
      }
      step_len = b;
      std::tie(new_norm, g1) = trial(step_len);
    }
    const double change = step_len * full;
    theta.swap(theta_trial);
    theta_p.swap(theta_p_trial);
    r.swap(r_trial);
    k_p.swap(k_trial);
    const double prev = rnorm;
    rnorm = new_norm;
    rep.newton_iterations = it + 1;
    rep.max_temperature_change = change;
    // Converged: the full Newton correction was small; or, on a full step (a short line-search
    // step says nothing about the distance to the solution), the next correction, estimated from
    // the residual reduction, would be; or the residual is negligible against the power put in.
    const double predicted = prev > 0.0 ? change * rnorm / prev : 0.0;
    if (full <= settings_.temperature_tolerance ||
        (step_len == 1.0 && predicted <= settings_.temperature_tolerance) ||
        rnorm <= settings_.residual_tolerance * power_scale || rnorm == 0.0) {
      rep.converged = true;
      break;
    }
  }
  rep.residual = rnorm;
  rep.linear_iterations = linear_iterations_;
  for (std::size_t a : free_)
    if (std::fabs(r[a]) >= rnorm) {
      rep.worst_node = a;
      break;
    }
  if (!rep.converged) {
    const std::string what = fmt::format(
        "Newton did not converge in {} iterations at t = {:g} s: max |ΔΘ| = {:g} K (tolerance {:g} K), "
        "max |R| = {:g} W at node {} (Θ = {:g} K)",
        settings_.max_newton_iterations, time_, rep.max_temperature_change, settings_.temperature_tolerance,
        rnorm, rep.worst_node, theta.empty() ? 0.0 : theta[rep.worst_node]);
    if (throw_on_failure_) throw Error("ThermalSolver: " + what, ErrorKind::physics);
    return rep;
  }
  // Ledger.
  double p_sum = 0.0, q_sum = 0.0, d_sum = 0.0;
  for (double p : power) p_sum += p;
  for (std::size_t s = 0; s < flux.size(); ++s) q_sum += flux[s] * surface_.areas[s];
  for (std::size_t a = 0; a < d_.nodes.size(); ++a)
    if (d_.nodes.fixed[a]) d_sum += r[a];
  ledger_.absorbed += p_sum * dt;
  ledger_.neumann += q_sum * dt;
  ledger_.dirichlet += d_sum * dt;
  ledger_.stored = stored_energy() - ledger_.initial_stored;
  if (settings_.scheme == TimeScheme::crank_nicolson) conduction(theta, theta_p, old_conduction_, k_p);
  time_ += dt;
  return rep;
}

const LinearSolveStats& ThermalSolver::linear_stats() const { return petsc_.stats(); }

std::string ThermalSolver::linear_description() const { return petsc_.describe("Eigen"); }

std::vector<double> ThermalSolver::internal_heat_flow(const std::vector<double>& nodal) const {
  require(nodal.size() == d_.nodes.size(), "ThermalSolver::internal_heat_flow: one value per node");
  std::vector<double> theta_p, c, k_p;
  update_points(nodal, theta_p);
  conduction(nodal, theta_p, c, k_p);
  return c;
}

void ThermalSolver::serialize(BinaryWriter& w) const {
  w.put_string("otm_thermal_solver");
  w.put_vector(d_.nodes.temperature);
  w.put_vector(d_.points.temperature);
  w.put(ledger_);
  w.put(time_);
  w.put_vector(old_conduction_);
  w.put<std::uint8_t>(old_conduction_valid_ ? 1 : 0);
}

void ThermalSolver::restore(BinaryReader& r) {
  if (r.get_string() != "otm_thermal_solver") throw Error("checkpoint: no OTM thermal solver state");
  auto nodes = r.get_vector<double>();
  auto points = r.get_vector<double>();
  if (nodes.size() != d_.nodes.size() || points.size() != d_.points.size())
    throw Error("checkpoint: the OTM discretisation differs from the scenario's");
  d_.nodes.temperature = std::move(nodes);
  d_.points.temperature = std::move(points);
  ledger_ = r.get<ThermalLedger>();
  time_ = r.get<double>();
  old_conduction_ = r.get_vector<double>();
  old_conduction_valid_ = r.get<std::uint8_t>() != 0;
}

}  // namespace slmsim::otm
