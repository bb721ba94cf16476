// Assembly of the thermo-mechanical OTM solver (tm_solver.hpp): the residual and the exact Jacobian of
// the coupled system at an unknown vector, accumulated point by point into a per-step sparsity
// pattern, with the cached hourglass matrices of the stabilisation and the affine inertia. Units: SI.
//
// Bit-identity: every entry receives its contributions in a fixed order (points in order, within a
// point the terms Bᵀ D B, stabilisation, inertia; then the nodal terms), the same order the former
// triplet assembly summed them in.
#include <algorithm>
#include <limits>

#include "slmsim/core/error.hpp"
#include "slmsim/otm/stabilisation.hpp"
#include "slmsim/otm/tm_solver.hpp"

namespace slmsim::otm {

namespace {
Eigen::Vector3d to_eigen(const Vec3& v) { return {v.x, v.y, v.z}; }
}  // namespace

void ThermoMechanicalSolver::invalidate_assembly_cache() const {
  cache_.hourglass_valid = false;
  cache_.pattern_valid = false;
}

const std::vector<Eigen::MatrixXd>& ThermoMechanicalSolver::hourglass_matrices() const {
  AssemblyCache& c = cache_;
  // S_p depends only on the LME data and the node and point positions, all frozen during a step:
  // computing it once per step instead of at every evaluate() gives the same matrices bit for bit.
  if (c.hourglass_valid && c.hourglass.size() == sf_.size() && c.node_positions == d_.nodes.positions &&
      c.point_positions == d_.points.positions)
    return c.hourglass;
  c.hourglass.resize(sf_.size());
  std::vector<Vec3> xl;
  for (std::size_t p = 0; p < sf_.size(); ++p) {
    const std::size_t o = sf_.offsets[p], n = sf_.neighbours(p);
    xl.resize(n);
    for (std::size_t m = 0; m < n; ++m) xl[m] = d_.nodes.positions[sf_.nodes[o + m]];
    c.hourglass[p] =
        hourglass_stiffness(std::span<const double>(sf_.values.data() + o, n),
                            std::span<const Vec3>(sf_.gradients.data() + o, n), xl, d_.points.positions[p]);
  }
  c.node_positions = d_.nodes.positions;
  c.point_positions = d_.points.positions;
  c.hourglass_valid = true;
  return c.hourglass;
}

void ThermoMechanicalSolver::build_jacobian_pattern() const {
  AssemblyCache& c = cache_;
  const std::size_t nn = d_.nodes.size(), np = sf_.size();
  const auto nd = static_cast<std::size_t>(nd_);
  // A rebuild on moved nodes mostly finds the same neighbour lists: the pattern then still holds.
  if (c.pattern_nodes == nn && c.pattern_offsets == sf_.offsets && c.pattern_neighbours == sf_.nodes) {
    c.pattern_valid = true;
    return;
  }
  c.pattern_nodes = 0;  // until complete
  // Node graph: a and b are adjacent when some point has both as neighbours (removed points too: a
  // superset of the entries is harmless, evaluate() leaves out the ones that receive nothing).
  // Points by node (counting sort), then per node b its adjacent nodes via a stamp array: no sort of
  // the Σ n² pairs, only of each node's short list.
  std::vector<std::size_t> first(nn + 1, 0);
  for (const std::uint32_t b : sf_.nodes) ++first[b + 1];
  for (std::size_t b = 0; b < nn; ++b) first[b + 1] += first[b];
  std::vector<std::size_t> at(first.begin(), first.end() - 1), entry(sf_.nodes.size());  // o + m2
  for (std::size_t k = 0; k < sf_.nodes.size(); ++k) entry[at[sf_.nodes[k]]++] = k;
  std::vector<std::size_t> point_of(sf_.nodes.size());
  for (std::size_t p = 0; p < np; ++p)
    for (std::size_t k = sf_.offsets[p]; k < sf_.offsets[p + 1]; ++k) point_of[k] = p;
  c.scatter_offsets.assign(np + 1, 0);
  for (std::size_t p = 0; p < np; ++p)
    c.scatter_offsets[p + 1] = c.scatter_offsets[p] + sf_.neighbours(p) * sf_.neighbours(p);
  c.scatter.resize(c.scatter_offsets[np]);
  c.adjacency_offsets.assign(nn + 1, 0);
  c.adjacency.clear();
  std::vector<std::size_t> stamp(nn, 0), index(nn, 0);
  std::vector<std::uint32_t> list;
  for (std::size_t b = 0; b < nn; ++b) {
    list.assign(1, static_cast<std::uint32_t>(b));
    stamp[b] = b + 1;
    for (std::size_t e = first[b]; e < first[b + 1]; ++e) {
      const std::size_t p = point_of[entry[e]];
      for (std::size_t k = sf_.offsets[p]; k < sf_.offsets[p + 1]; ++k)
        if (stamp[sf_.nodes[k]] != b + 1) {
          stamp[sf_.nodes[k]] = b + 1;
          list.push_back(sf_.nodes[k]);
        }
    }
    std::sort(list.begin(), list.end());
    const std::size_t base = c.adjacency.size();
    for (std::size_t j = 0; j < list.size(); ++j) index[list[j]] = j;
    c.adjacency.insert(c.adjacency.end(), list.begin(), list.end());
    c.adjacency_offsets[b + 1] = c.adjacency.size();
    // Scatter entries of column block b: map[m n + m2] of every point p with node b at m2.
    for (std::size_t e = first[b]; e < first[b + 1]; ++e) {
      const std::size_t k2 = entry[e], p = point_of[k2], o = sf_.offsets[p], n = sf_.neighbours(p);
      std::uint32_t* map = c.scatter.data() + c.scatter_offsets[p] + (k2 - o);
      for (std::size_t m = 0; m < n; ++m)
        map[m * n] = static_cast<std::uint32_t>(nd * (nd * base + index[sf_.nodes[o + m]]));
    }
  }
  require(nd * nd * c.adjacency.size() <= static_cast<std::size_t>(std::numeric_limits<int>::max()),
          "ThermoMechanicalSolver: the Jacobian has too many entries for 32-bit sparse indices");
  c.values.assign(nd * nd * c.adjacency.size(), 0.0);
  c.present.assign(c.values.size(), 0);
  c.pattern_nodes = nn;
  c.pattern_offsets = sf_.offsets;
  c.pattern_neighbours = sf_.nodes;
  c.pattern_valid = true;
}

/// State of one evaluate() call shared by its parts: the flags, the Jacobian's target arrays and the work
/// buffers reused over the points (no allocation while the neighbour count repeats).
struct ThermoMechanicalSolver::EvaluateState {
  double dt = 0.0;
  bool thermal = true;
  std::size_t nd = 4;
  bool stab_u = false, stab_t = false, inertia = false;
  const std::vector<Eigen::MatrixXd>* hourglass = nullptr;
  std::vector<std::uint8_t> skip;  // dof whose row and column are left out (constrained Dirichlet)
  double* kv = nullptr;            // the pattern's values (null: no Jacobian)
  std::uint8_t* present = nullptr;
  LocalVector w;
  LocalMatrix D;
  Eigen::MatrixXd B, DB, A, Mp, Fm;
  Eigen::VectorXd rl, ui, f;
  // Per point: the stabilisation coefficients and S_p.
  double cs = 0.0, ct = 0.0;
  const Eigen::MatrixXd* S = nullptr;
  // Per surface point with surface fluxes: the load (f, q) and SB = ∂(f, q)/∂z B (surface_fluxes.hpp).
  bool surface_load = false;
  std::vector<double> ws;  // weights of the surface load per neighbour (see assemble_point)
  SurfaceLoad fl;
  SurfaceTangent Dl;
  Eigen::MatrixXd SB;
};

bool ThermoMechanicalSolver::dof_is_fixed(std::size_t a, int k) const {
  // Light nodes (TmSettings::inactive_mass_fraction) lose only their displacement unknowns; the
  // temperature of every node that carries mass stays an unknown.
  // fixed_u_: 1 all three components, otherwise bit k + 1 for component k (fix_displacement_component).
  if (k < 3) return !active_[a] || fixed_u_[a] == 1 || ((fixed_u_[a] >> (k + 1)) & 1u) != 0;
  return !thermal_active_[a] || fixed_t_[a] != 0;
}

std::size_t ThermoMechanicalSolver::diagonal_entry(std::size_t a, int k) const {
  // Position of the diagonal entry of dof (a, k) in the pattern's values.
  const auto nd = static_cast<std::size_t>(nd_);
  const std::size_t first = cache_.adjacency_offsets[a], deg = cache_.adjacency_offsets[a + 1] - first;
  const auto it = std::lower_bound(cache_.adjacency.begin() + static_cast<std::ptrdiff_t>(first),
                                   cache_.adjacency.begin() + static_cast<std::ptrdiff_t>(first + deg),
                                   static_cast<std::uint32_t>(a));
  const auto idx = static_cast<std::size_t>(it - cache_.adjacency.begin()) - first;
  const auto kk = static_cast<std::size_t>(k);
  return nd * (nd * first + kk * deg + idx) + kk;
}

void ThermoMechanicalSolver::evaluate(double dt, const Eigen::VectorXd& x, Eigen::VectorXd& r,
                                      Eigen::SparseMatrix<double>* K, std::span<const double> power,
                                      bool constrained) const {
  const std::size_t nn = d_.nodes.size(), np = d_.points.size();
  const Eigen::Index ndof = static_cast<Eigen::Index>(dof_count());
  require(x.size() == ndof, "ThermoMechanicalSolver::evaluate: wrong unknown vector size");
  require(power.empty() || power.size() == np,
          "ThermoMechanicalSolver: one power per material point expected");
  EvaluateState s;
  s.dt = dt;
  s.thermal = nd_ == 4;
  s.nd = static_cast<std::size_t>(nd_);
  r.setZero(ndof);
  // The Jacobian is accumulated straight into the values of a per-step sparsity pattern (see
  // build_jacobian_pattern) instead of a triplet list and setFromTriplets: each entry receives its
  // contributions in the same order as the triplets were summed (points in order, then the nodal
  // terms), so the values are the same bit for bit.
  if (K) {
    if (!cache_.pattern_valid || cache_.pattern_nodes != nn) build_jacobian_pattern();
    std::fill(cache_.values.begin(), cache_.values.end(), 0.0);
    std::fill(cache_.present.begin(), cache_.present.end(), std::uint8_t{0});
    s.kv = cache_.values.data();
    s.present = cache_.present.data();
    s.skip.assign(static_cast<std::size_t>(ndof), 0);
    if (constrained)
      for (std::size_t a = 0; a < nn; ++a)
        for (int k = 0; k < nd_; ++k)
          s.skip[s.nd * a + static_cast<std::size_t>(k)] = dof_is_fixed(a, k) ? 1 : 0;
  }
  // Hourglass stabilisation and affine inertia need S_p (cached for the step).
  s.stab_u = settings_.stabilisation > 0.0;
  s.stab_t = s.thermal && settings_.thermal_stabilisation > 0.0;
  s.inertia = settings_.mass != MassMatrix::lumped;
  s.hourglass =
      s.stab_u || s.stab_t || settings_.mass == MassMatrix::affine ? &hourglass_matrices() : nullptr;
  for (std::size_t p = 0; p < np; ++p)
    if (!removed_[p]) assemble_point(p, x, r, power, s);
  assemble_nodal_terms(x, r, s);
  if (constrained) {
    for (std::size_t a = 0; a < nn; ++a)
      for (int k = 0; k < nd_; ++k)
        if (dof_is_fixed(a, k)) {
          const auto row = static_cast<Eigen::Index>(nd_ * a + static_cast<std::size_t>(k));
          r(row) = 0.0;
          if (K) s.kv[diagonal_entry(a, k)] += 1.0;
        }
  }
  if (K) compress_jacobian(*K);
}

void ThermoMechanicalSolver::gather_point(std::size_t p, const Eigen::VectorXd& x, bool thermal,
                                          Eigen::Matrix3d& dF, double& th, Eigen::Vector3d& G,
                                          Eigen::Vector3d* du) const {
  const std::size_t o = sf_.offsets[p], n = sf_.neighbours(p);
  dF = Eigen::Matrix3d::Identity();
  th = 0.0;
  G = Eigen::Vector3d::Zero();
  if (du) *du = Eigen::Vector3d::Zero();
  for (std::size_t m = 0; m < n; ++m) {
    const std::size_t a = sf_.nodes[o + m];
    const double N = sf_.values[o + m];
    const Eigen::Vector3d g = to_eigen(sf_.gradients[o + m]);
    const Eigen::Vector3d u = x.segment<3>(static_cast<Eigen::Index>(nd_ * a));
    dF += u * g.transpose();
    if (du) *du += N * u;
    const double tha = thermal ? x(static_cast<Eigen::Index>(nd_ * a + 3)) : d_.nodes.temperature[a];
    th += N * tha;
    G += tha * g;
  }
}

void ThermoMechanicalSolver::assemble_point(std::size_t p, const Eigen::VectorXd& x, Eigen::VectorXd& r,
                                            std::span<const double> power, EvaluateState& s) const {
  const bool thermal = s.thermal;
  const bool want_k = s.kv != nullptr;
  const std::size_t o = sf_.offsets[p], n = sf_.neighbours(p);
  const auto nl = static_cast<Eigen::Index>(n) * nd_;
  Eigen::Matrix3d dF;
  double th;
  Eigen::Vector3d G;
  gather_point(p, x, thermal, dF, th, G);
  Eigen::MatrixXd& B = s.B;
  B.setZero(13, nl);
  for (std::size_t m = 0; m < n; ++m) {
    const double N = sf_.values[o + m];
    const Eigen::Vector3d g = to_eigen(sf_.gradients[o + m]);
    const auto c = static_cast<Eigen::Index>(m) * nd_;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) B(3 * i + j, c + i) = g(j);
    if (thermal) {
      B(9, c + 3) = N;
      for (int j = 0; j < 3; ++j) B(10 + j, c + 3) = g(j);
    }
  }
  LocalContext ctx;
  ctx.F_n = pm_.F[p];
  ctx.volume_n = d_.points.volume[p];
  ctx.dt = s.dt;
  ctx.theta_n = d_.points.temperature[p];
  ctx.surface = !pm_.surface.empty() && pm_.surface[p];
  if (ctx.surface) {
    ctx.area_n = pm_.area[p];
    ctx.normal_n = pm_.normal[p];
  }
  ctx.conductivity = thermal ? &material_.conductivity : nullptr;
  const LocalVector z = local_variables(dF, th, G);
  local_response(mp_, ctx, z, s.w, want_k ? &s.D : nullptr);
  s.rl.noalias() = B.transpose() * s.w;
  // Surface fluxes: R^u_a += N_a f, R^Θ_a += N_a q (surface_fluxes.hpp), tangent SB = ∂(f, q)/∂z B.
  s.surface_load = ctx.surface && settings_.surface_fluxes.any() && takes_surface_fluxes(p);
  if (s.surface_load) {
    surface_load(mp_, settings_.surface_fluxes, ctx, z, s.fl, want_k ? &s.Dl : nullptr);
    if (want_k) s.SB.noalias() = s.Dl * B;
    // The load acts on the surface the point represents, δ = V_p/(2 a_p) (half the layer the point
    // stands for) outside it along n: weights N_a(x_p + δ n) ≈ N_a + δ n·∇N_a (Σ = 1, so the total force
    // and heat are unchanged). With N_a(x_p) alone the load sits half a layer inside the body, and a
    // sheared film under a Marangoni traction is off by tens of per cent (otm_surface_fluxes.md).
    const double delta = 0.5 * d_.points.volume[p] / pm_.area[p];
    s.ws.resize(n);
    for (std::size_t m = 0; m < n; ++m) {
      const Eigen::Vector3d g = to_eigen(sf_.gradients[o + m]);
      s.ws[m] = sf_.values[o + m] + delta * pm_.normal[p].dot(g);
      const auto c = static_cast<Eigen::Index>(m) * nd_;
      for (int k = 0; k < nd_; ++k) s.rl(c + k) += s.ws[m] * s.fl(k);
    }
  }
  if (want_k) {
    // DB = D B exploiting the sparsity of B (3 entries per displacement column, 4 per temperature
    // column); the local Jacobian Bᵀ D B is formed entry by entry in scatter_point_jacobian.
    const LocalMatrix& D = s.D;
    s.DB.resize(13, nl);
    for (std::size_t m = 0; m < n; ++m) {
      const Eigen::Vector3d g = to_eigen(sf_.gradients[o + m]);
      const auto c = static_cast<Eigen::Index>(m) * nd_;
      for (int i = 0; i < 3; ++i)
        s.DB.col(c + i) = D.col(3 * i) * g(0) + D.col(3 * i + 1) * g(1) + D.col(3 * i + 2) * g(2);
      if (thermal)
        s.DB.col(c + 3) =
            D.col(9) * sf_.values[o + m] + D.col(10) * g(0) + D.col(11) * g(1) + D.col(12) * g(2);
    }
  }
  add_point_stabilisation_and_inertia(p, x, s);
  for (std::size_t m = 0; m < n; ++m) {
    const std::size_t a = sf_.nodes[o + m];
    for (int k = 0; k < nd_; ++k)
      r(static_cast<Eigen::Index>(nd_ * a + static_cast<std::size_t>(k))) +=
          s.rl(static_cast<Eigen::Index>(m) * nd_ + k);
  }
  if (want_k) scatter_point_jacobian(p, s);
  if (thermal && !power.empty() && power[p] != 0.0) {
    // Consistent load N_a P_p; with TmSettings::deposit_mass_fraction the weights N_a w_a / Σ N_b w_b.
    double scale = power[p];
    if (!deposit_weight_.empty()) {
      double sum = 0.0;
      for (std::size_t m = 0; m < n; ++m) sum += sf_.values[o + m] * deposit_weight_[sf_.nodes[o + m]];
      scale = sum > 0.0 ? power[p] / sum : 0.0;
    }
    for (std::size_t m = 0; m < n; ++m) {
      const std::size_t a = sf_.nodes[o + m];
      const double w = deposit_weight_.empty() ? 1.0 : deposit_weight_[a];
      r(static_cast<Eigen::Index>(nd_) * static_cast<Eigen::Index>(a) + 3) -= sf_.values[o + m] * w * scale;
    }
  }
}

void ThermoMechanicalSolver::add_point_stabilisation_and_inertia(std::size_t p, const Eigen::VectorXd& x,
                                                                 EvaluateState& s) const {
  const std::size_t o = sf_.offsets[p], n = sf_.neighbours(p);
  const double dt = s.dt, h = d_.spacing;
  Eigen::VectorXd& rl = s.rl;
  // Hourglass stabilisation (coefficients frozen at the step-start temperature of the point).
  s.S = s.hourglass ? &(*s.hourglass)[p] : nullptr;
  s.cs = 0.0;
  s.ct = 0.0;
  if (s.stab_u || s.stab_t) {
    const double thn = d_.points.temperature[p];
    const double V = d_.points.volume[p];
    if (s.stab_u) {
      const double phi = liquid_fraction(mp_, thn);
      const double mu = (1.0 - phi) * shear_modulus(mp_, thn) + phi * viscosity(mp_, thn) / dt;
      s.cs = settings_.stabilisation * mu * V / (h * h);
      s.ui.resize(static_cast<Eigen::Index>(n));
      for (int i = 0; i < 3; ++i) {
        for (std::size_t m = 0; m < n; ++m)
          s.ui(static_cast<Eigen::Index>(m)) =
              x(static_cast<Eigen::Index>(nd_) * static_cast<Eigen::Index>(sf_.nodes[o + m]) + i);
        s.f.noalias() = s.cs * (*s.S * s.ui);
        for (std::size_t l = 0; l < n; ++l)
          rl(static_cast<Eigen::Index>(l) * nd_ + i) += s.f(static_cast<Eigen::Index>(l));
      }
    }
    if (s.stab_t) {
      s.ct = settings_.thermal_stabilisation * material_.conductivity(thn) * V / (h * h);
      s.ui.resize(static_cast<Eigen::Index>(n));
      for (std::size_t m = 0; m < n; ++m)
        s.ui(static_cast<Eigen::Index>(m)) =
            x(static_cast<Eigen::Index>(nd_) * static_cast<Eigen::Index>(sf_.nodes[o + m]) + 3);
      s.f.noalias() = s.ct * (*s.S * s.ui);
      for (std::size_t l = 0; l < n; ++l)
        rl(static_cast<Eigen::Index>(l) * nd_ + 3) += s.f(static_cast<Eigen::Index>(l));
    }
  }
  // Consistent (and affine) inertia m_p N_a Σ_b N_b (u_b/Δt − v_b)/Δt (+ m_p S_p (u/Δt − v)/Δt).
  if (s.inertia) {
    const double cm = d_.points.mass[p];
    s.A.resize(static_cast<Eigen::Index>(n), 3);  // (u/Δt − v)/Δt of the neighbours
    for (std::size_t m = 0; m < n; ++m) {
      const std::size_t a = sf_.nodes[o + m];
      s.A.row(static_cast<Eigen::Index>(m)) =
          ((x.segment<3>(static_cast<Eigen::Index>(nd_ * a)) / dt - to_eigen(velocity_[a])) / dt).transpose();
    }
    const Eigen::Map<const Eigen::VectorXd> Nv(sf_.values.data() + o, static_cast<Eigen::Index>(n));
    s.Mp.noalias() = cm * Nv * Nv.transpose();
    if (settings_.mass == MassMatrix::affine) s.Mp += cm * *s.S;
    s.Fm.noalias() = s.Mp * s.A;
    for (std::size_t m = 0; m < n; ++m)
      for (int i = 0; i < 3; ++i)
        rl(static_cast<Eigen::Index>(m) * nd_ + i) += s.Fm(static_cast<Eigen::Index>(m), i);
  }
}

void ThermoMechanicalSolver::scatter_point_jacobian(std::size_t p, EvaluateState& s) const {
  // Local Jacobian entry (m k, m2 k2) = (Bᵀ D B) + c_s S_mm2 [k = k2 < 3] + c_t S_mm2 [k = k2 = 3]
  // + M_mm2/Δt² [k = k2 < 3], each term added in this order (as the former dense local matrix
  // did, so the sums are the same bit for bit), scattered straight into the pattern: entry
  // (nd a + k, nd b + k2) sits at map[m2] + k + k2 nd deg(b) (build_jacobian_pattern). As with
  // the former triplets, zero contributions are skipped, and an entry is in the matrix once it
  // has received a non-zero one (its sum may still cancel to an explicit 0).
  const std::size_t o = sf_.offsets[p], n = sf_.neighbours(p), nd = s.nd;
  const double dt = s.dt;
  const std::uint32_t* map = cache_.scatter.data() + cache_.scatter_offsets[p];
  const Eigen::MatrixXd* S = s.S;
  for (std::size_t m = 0; m < n; ++m) {
    const std::size_t a = sf_.nodes[o + m];
    const double g0 = sf_.gradients[o + m].x, g1 = sf_.gradients[o + m].y, g2 = sf_.gradients[o + m].z;
    const double Nm = sf_.values[o + m];
    for (int k = 0; k < nd_; ++k) {
      if (s.skip[nd * a + static_cast<std::size_t>(k)]) continue;
      const auto kk = static_cast<std::size_t>(k);
      for (std::size_t m2 = 0; m2 < n; ++m2) {
        const std::size_t b = sf_.nodes[o + m2];
        const std::size_t stride = nd * (cache_.adjacency_offsets[b + 1] - cache_.adjacency_offsets[b]);
        const std::size_t at = map[m * n + m2] + kk;
        const double* db = s.DB.data() + 13 * static_cast<Eigen::Index>(m2) * nd_;  // column m2 nd
        const auto mi = static_cast<Eigen::Index>(m), mj = static_cast<Eigen::Index>(m2);
        for (std::size_t k2 = 0; k2 < nd; ++k2, db += 13) {
          if (s.skip[nd * b + k2]) continue;
          double v = k < 3 ? g0 * db[3 * k] + g1 * db[3 * k + 1] + g2 * db[3 * k + 2]
                           : Nm * db[9] + g0 * db[10] + g1 * db[11] + g2 * db[12];
          if (s.surface_load) v += s.ws[m] * s.SB(k, mj * nd_ + static_cast<Eigen::Index>(k2));
          if (kk == k2) {
            if (k < 3) {
              if (s.stab_u) v += s.cs * (*S)(mi, mj);
              if (s.inertia) v += s.Mp(mi, mj) / (dt * dt);
            } else if (s.stab_t) {
              v += s.ct * (*S)(mi, mj);
            }
          }
          if (v != 0.0) {
            const std::size_t q = at + k2 * stride;
            s.kv[q] += v;
            s.present[q] = 1;
          }
        }
      }
    }
  }
}

void ThermoMechanicalSolver::assemble_nodal_terms(const Eigen::VectorXd& x, Eigen::VectorXd& r,
                                                  EvaluateState& s) const {
  // Nodal terms: inertia, gravity, heat capacity (lumped).
  const double dt = s.dt;
  const bool want_k = s.kv != nullptr;
  const auto& capp = material_.apparent_heat_capacity();
  for (std::size_t a = 0; a < d_.nodes.size(); ++a) {
    const double M = mass_[a], Ml = settings_.mass == MassMatrix::lumped ? M : 0.0;  // lumped inertia
    const auto b = static_cast<Eigen::Index>(nd_ * a);
    for (int i = 0; i < 3; ++i) {
      r(b + i) += Ml * (x(b + i) / dt - velocity_[a][i]) / dt - M * settings_.gravity[i];
      if (want_k && !s.skip[static_cast<std::size_t>(b + i)]) s.kv[diagonal_entry(a, i)] += Ml / (dt * dt);
    }
    if (s.thermal) {
      const double tha = x(b + 3);
      r(b + 3) += M * (material_.enthalpy(tha) - material_.enthalpy(d_.nodes.temperature[a])) / dt;
      if (want_k && !s.skip[static_cast<std::size_t>(b + 3)]) {
        const double thn = d_.nodes.temperature[a];
        const double c = settings_.secant_capacity && std::abs(tha - thn) > 1e-3
                             ? (material_.enthalpy(tha) - material_.enthalpy(thn)) / (tha - thn)
                             : capp(tha);
        s.kv[diagonal_entry(a, 3)] += M * c / dt;
      }
    }
  }
}

void ThermoMechanicalSolver::compress_jacobian(Eigen::SparseMatrix<double>& K) const {
  // Compressed columns of the entries the triplet assembly had: those that received a non-zero
  // point contribution, and every diagonal (the nodal terms and the Dirichlet identity were always
  // emitted): the same matrix, structure included (SparseLU's ordering depends on it).
  const std::size_t nn = d_.nodes.size(), nd = static_cast<std::size_t>(nd_);
  const auto ndof = static_cast<Eigen::Index>(dof_count());
  const double* kv = cache_.values.data();
  const std::uint8_t* present = cache_.present.data();
  K.resize(ndof, ndof);
  K.resizeNonZeros(static_cast<Eigen::Index>(cache_.values.size()));
  int* outer = K.outerIndexPtr();
  int* inner = K.innerIndexPtr();
  double* value = K.valuePtr();
  int count = 0;
  for (std::size_t b = 0; b < nn; ++b) {
    const std::size_t first = cache_.adjacency_offsets[b], deg = cache_.adjacency_offsets[b + 1] - first;
    for (std::size_t k2 = 0; k2 < nd; ++k2) {
      const std::size_t column = nd * b + k2;
      outer[column] = count;
      const double* v = kv + nd * (nd * first + k2 * deg);
      for (std::size_t j = 0; j < deg; ++j)
        for (std::size_t k = 0; k < nd; ++k) {
          const std::size_t row = nd * cache_.adjacency[first + j] + k;
          const std::size_t q = nd * (nd * first + k2 * deg) + nd * j + k;
          if (present[q] || row == column) {
            inner[count] = static_cast<int>(row);
            value[count] = v[nd * j + k];
            ++count;
          }
        }
    }
  }
  outer[ndof] = count;
  K.resizeNonZeros(count);
}

}  // namespace slmsim::otm
