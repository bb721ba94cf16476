#include "slmsim/otm/tm_solver.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>

#include "slmsim/core/error.hpp"
#include "slmsim/otm/stabilisation.hpp"

namespace slmsim::otm {

namespace {
using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}
}  // namespace

ThermoMechanicalSolver::ThermoMechanicalSolver(Discretisation& d, const material::Material& material,
                                               const MechanicsParameters& mechanics,
                                               const TmSettings& settings)
    : d_(d), material_(material), mp_(mechanics), settings_(settings), nd_(settings.thermal ? 4 : 3) {
  require(d.spacing > 0.0, "ThermoMechanicalSolver: the discretisation has no spacing");
  // γ(Θ) = max(γ₀ + γ'(Θ − Θ_γ), 0) varies for some Θ > 0 unless γ' = 0 or it is zero for all Θ > 0.
  const double g0 = mp_.surface_tension, g1 = mp_.surface_tension_slope;
  const bool energy_varies = !mp_.isothermal_surface_energy && g1 != 0.0 &&
                             !(g1 < 0.0 && g0 <= g1 * mp_.surface_tension_temperature);
  if (settings_.surface_fluxes.marangoni && energy_varies)
    throw Error(
        "ThermoMechanicalSolver: the Marangoni traction together with a temperature-dependent surface "
        "energy γ(Θ) a counts the Marangoni stress twice (the energy's variation holds ∇_s γ; docs/theory.md "
        "§9): set MechanicsParameters::isothermal_surface_energy with the traction");
  sf_ = build_shape_functions(d_.points.positions, d_.nodes.positions, d_.spacing, settings_.lme);
  const std::size_t np = d_.points.size(), nn = d_.nodes.size();
  pm_.resize(np);
  removed_.assign(np, 0);
  for (std::size_t p = 0; p < np; ++p) pm_.initial_volume[p] = d_.points.volume[p];
  initial_mass_ = d_.points.mass;
  velocity_.assign(nn, Vec3{0, 0, 0});
  fixed_u_.assign(nn, 0);
  fixed_t_.assign(nn, 0);
  fixed_value_t_.assign(nn, 0.0);
  for (std::size_t a = 0; a < nn; ++a)
    if (a < d_.nodes.fixed.size() && d_.nodes.fixed[a]) fix_temperature(a, d_.nodes.temperature[a]);
  update_masses();
  for (std::size_t p = 0; p < np; ++p) d_.points.temperature[p] = sf_.interpolate(p, d_.nodes.temperature);
  initial_stored_ = stored_heat();
  if (settings_.linear.backend == LinearBackend::petsc)  // a bad PETSc option fails here, not in a step
    linear_ = make_petsc_solver(settings_.linear, LinearSystem::thermo_mechanical, nd_);
}

void ThermoMechanicalSolver::fix_displacement(std::size_t a) {
  require(a < d_.nodes.size(), "ThermoMechanicalSolver: node index out of range");
  fixed_u_[a] = 1;  // 1: all three components (the checkpoint's meaning since format 1)
  velocity_[a] = Vec3{0, 0, 0};
}

void ThermoMechanicalSolver::fix_displacement_component(std::size_t a, int k) {
  require(a < d_.nodes.size() && k >= 0 && k < 3, "ThermoMechanicalSolver: node or component out of range");
  if (fixed_u_[a] != 1) fixed_u_[a] = static_cast<std::uint8_t>(fixed_u_[a] | (2u << k));  // bits 1..3
  velocity_[a][k] = 0.0;
}

void ThermoMechanicalSolver::fix_temperature(std::size_t a, double theta) {
  require(a < d_.nodes.size(), "ThermoMechanicalSolver: node index out of range");
  fixed_t_[a] = 1;
  fixed_value_t_[a] = theta;
  d_.nodes.temperature[a] = theta;
}

void ThermoMechanicalSolver::detect_surface(const SurfaceSettings& s, double exact_area,
                                            double point_spacing) {
  const double hp = point_spacing > 0.0 ? point_spacing : d_.spacing;
  const SurfacePoints sp = otm::detect_surface(d_.points.positions, d_.points.volume, hp, s, exact_area);
  pm_.surface = sp.surface;
  pm_.normal = sp.normal;
  pm_.area = sp.area;
  surface_settings_ = s;
  surface_spacing_ = hp;
  surface_area_scale_ = exact_area > 0.0 && sp.raw_area > 0.0 ? exact_area / sp.raw_area : 1.0;
}

void ThermoMechanicalSolver::exclude_from_surface_fluxes(std::size_t p) {
  require(p < d_.points.size(), "ThermoMechanicalSolver: point index out of range");
  no_flux_.resize(d_.points.size(), 0);
  no_flux_[p] = 1;
}

void ThermoMechanicalSolver::exclude_from_surface(std::size_t p) {
  require(p < d_.points.size() && p < pm_.surface.size(),
          "ThermoMechanicalSolver: point index out of range (or no surface detected)");
  pm_.surface[p] = 0;
  pm_.area[p] = 0.0;
  invalidate_assembly_cache();
}

void ThermoMechanicalSolver::update_masses() {
  mass_.assign(d_.nodes.size(), 0.0);
  for (std::size_t p = 0; p < sf_.size(); ++p)
    for (std::size_t k = sf_.offsets[p]; k < sf_.offsets[p + 1]; ++k)
      mass_[sf_.nodes[k]] += sf_.values[k] * d_.points.mass[p];
  double total = 0.0;
  std::size_t carrying = 0;
  for (const double M : mass_)
    if (M > 0.0) {
      total += M;
      ++carrying;
    }
  const double mean = carrying ? total / static_cast<double>(carrying) : 0.0;
  const auto weights = [&](double fraction, std::vector<double>& w) {
    w.assign(mass_.size(), 1.0);
    if (fraction > 0.0 && mean > 0.0)
      for (std::size_t a = 0; a < mass_.size(); ++a) w[a] = std::min(1.0, mass_[a] / (fraction * mean));
  };
  weights(settings_.deposit_mass_fraction, deposit_weight_);
  if (settings_.deposit_mass_fraction <= 0.0) deposit_weight_.clear();  // plain N_a: no weights
  active_.assign(mass_.size(), 0);
  thermal_active_.assign(mass_.size(), 0);
  for (std::size_t a = 0; a < mass_.size(); ++a) {
    active_[a] = mass_[a] > 0.0 && mass_[a] > settings_.inactive_mass_fraction * mean ? 1 : 0;
    thermal_active_[a] = mass_[a] > 0.0 ? 1 : 0;
  }
  weights(settings_.mass_weighted_convergence ? 1.0 : 0.0, convergence_weight_);
}

Eigen::VectorXd ThermoMechanicalSolver::predictor(double dt) const {
  const std::size_t nn = d_.nodes.size();
  Eigen::VectorXd x = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(dof_count()));
  for (std::size_t a = 0; a < nn; ++a) {
    const auto b = static_cast<Eigen::Index>(nd_ * a);
    for (int i = 0; i < 3; ++i)
      if (!dof_is_fixed(a, i)) x(b + i) = dt * velocity_[a][i];
    if (nd_ == 4) x(b + 3) = fixed_t_[a] ? fixed_value_t_[a] : d_.nodes.temperature[a];
  }
  return x;
}

TmStepReport ThermoMechanicalSolver::step(double dt, std::span<const double> power) {
  require(dt > 0.0, "ThermoMechanicalSolver: the time step must be positive");
  TmStepReport rep;
  const std::size_t nn = d_.nodes.size();
  const double h = d_.spacing;
  Eigen::VectorXd x = predictor(dt), r, r_try, x_try;
  Eigen::SparseMatrix<double> K;
  auto t0 = Clock::now();
  try {
    evaluate(dt, x, r, &K, power, true);
  } catch (const Error&) {
    // The predictor u = Δt v^n inverts a point (fast flow near a sharp neck): start from u = 0.
    for (std::size_t a = 0; a < nn; ++a)
      for (int i = 0; i < 3; ++i) x(static_cast<Eigen::Index>(nd_ * a) + i) = 0.0;
    evaluate(dt, x, r, &K, power, true);
  }
  rep.assembly_seconds += seconds_since(t0);
  // Merit: the Jacobi-scaled residual r_i/K_ii (the correction a row asks for, in m or K) divided by
  // the Newton tolerance of its unknown (displacement_tolerance·h or temperature_tolerance), so that
  // displacement and temperature rows are compared in one dimensionless measure (the tolerances say
  // which errors are equivalent). Unscaled, a temperature row converged to 1e-4 K weighed as much as a
  // 1e-4 m (= 25 h at h = 4 µm) displacement error: the line search then rejected the full Newton steps
  // of a physical-unit drop (their small quadratic heating error) and Newton stalled.
  Eigen::VectorXd scale = K.diagonal().cwiseAbs();
  const double tol_u = settings_.displacement_tolerance * h, tol_t = settings_.temperature_tolerance;
  for (Eigen::Index i = 0; i < scale.size(); ++i)
    scale(i) = (scale(i) > 0.0 ? 1.0 / scale(i) : 1.0) / (i % nd_ < 3 ? tol_u : tol_t);
  auto merit = [&](const Eigen::VectorXd& v) { return v.cwiseProduct(scale).norm(); };
  double m0 = merit(r), m = m0;
  rep.residual_history.push_back(m);
  bool analysed = false;  // the Jacobian's pattern is fixed within a step (LU: analysed once)
  if (m0 == 0.0) rep.converged = true;
  for (int it = 1; it <= settings_.max_newton_iterations && !rep.converged; ++it) {
    t0 = Clock::now();
    Eigen::VectorXd dx;
    // Symmetric Jacobi equilibration K̂ = S K S, S = diag(|K_ii|^{-1/2}): displacement rows (~E h)
    // and temperature rows (~k h, M c/Δt) differ by ~1e9, which costs the LU digits otherwise.
    Eigen::VectorXd eq = K.diagonal().cwiseAbs();
    for (Eigen::Index i = 0; i < eq.size(); ++i) eq(i) = eq(i) > 0.0 ? 1.0 / std::sqrt(eq(i)) : 1.0;
    K = eq.asDiagonal() * K * eq.asDiagonal();
    const Eigen::VectorXd rhs = -(eq.cwiseProduct(r));
    K.makeCompressed();
    dx = eq.cwiseProduct(solve_newton_system(K, rhs, analysed, it));
    analysed = true;
    rep.solve_seconds += seconds_since(t0);
    t0 = Clock::now();
    double alpha = 1.0;
    bool accepted = false;
    for (int ls = 0; ls <= settings_.line_search_steps; ++ls) {
      x_try = x + alpha * dx;
      bool ok = true;
      try {
        evaluate(dt, x_try, r_try, nullptr, power, true);
      } catch (const Error&) {
        ok = false;  // an inverted point: shorten the step
      }
      if (ok) {
        const double mt = merit(r_try);
        if (mt <= (1.0 - 1e-4 * alpha) * m || ls == settings_.line_search_steps || mt <= 1e-14 * m0) {
          m = mt;
          accepted = true;
          break;
        }
      }
      alpha *= 0.5;
      ++rep.line_search_cuts;
    }
    rep.assembly_seconds += seconds_since(t0);
    if (!accepted)
      throw Error(fmt::format("OTM thermo-mechanical step at t = {:g} s: the line search found no admissible "
                              "displacement (Newton iteration {})",
                              time_, it),
                  ErrorKind::physics);
    x.swap(x_try);
    r.swap(r_try);
    rep.residual_history.push_back(m);
    rep.newton_iterations = it;
    double du = 0.0, dth = 0.0;
    for (std::size_t a = 0; a < nn; ++a) {
      const double w = convergence_weight_[a];
      for (int i = 0; i < 3; ++i)
        du = std::max(du, w * std::abs(alpha * dx(static_cast<Eigen::Index>(nd_ * a) + i)));
      if (nd_ == 4) dth = std::max(dth, w * std::abs(alpha * dx(static_cast<Eigen::Index>(nd_ * a) + 3)));
    }
    if ((du <= settings_.displacement_tolerance * h && dth <= settings_.temperature_tolerance) ||
        m <= settings_.residual_tolerance * m0)
      rep.converged = true;
    if (!rep.converged && it < settings_.max_newton_iterations) {
      t0 = Clock::now();
      evaluate(dt, x, r, &K, power, true);  // the Jacobian at the accepted iterate
      rep.assembly_seconds += seconds_since(t0);
    }
  }
  if (!rep.converged) {
    Eigen::Index worst = 0;
    (void)r.cwiseProduct(scale).cwiseAbs().maxCoeff(&worst);
    const auto a = static_cast<std::size_t>(worst) / static_cast<std::size_t>(nd_);
    const int k = static_cast<int>(static_cast<std::size_t>(worst) % static_cast<std::size_t>(nd_));
    throw Error(
        fmt::format("OTM thermo-mechanical step at t = {:g} s (dt = {:g} s): Newton did not converge in {} "
                    "iterations (scaled residual {:g}, first {:g}; largest at node {} {}, Θ = {:g} K, "
                    "nodal mass {:g} kg; last scaled residuals {:.3g}, line-search cuts {})",
                    time_, dt, settings_.max_newton_iterations, m, m0, a,
                    k < 3 ? fmt::format("u_{}", "xyz"[k]) : std::string("Θ"),
                    nd_ == 4 ? x(nd_ * static_cast<Eigen::Index>(a) + 3) : d_.nodes.temperature[a], mass_[a],
                    fmt::join(rep.residual_history.end() -
                                  std::min<std::ptrdiff_t>(8, std::ssize(rep.residual_history)),
                              rep.residual_history.end(), ", "),
                    rep.line_search_cuts),
        ErrorKind::physics);
  }

  t0 = Clock::now();
  try {
    rep.max_displacement = commit(dt, x, power);
  } catch (const Error& e) {
    throw TmStateError(fmt::format("OTM thermo-mechanical step at t = {:g} s: the update after the converged "
                                   "step failed: {}",
                                   time_, e.what()),
                       ErrorKind::physics);
  }
  rep.update_seconds = seconds_since(t0);
  return rep;
}

Eigen::VectorXd ThermoMechanicalSolver::solve_newton_system(const Eigen::SparseMatrix<double>& K,
                                                            const Eigen::VectorXd& rhs, bool same_pattern,
                                                            int iteration) {
  const bool petsc = settings_.linear.backend == LinearBackend::petsc;
  if (!linear_)
    linear_ = petsc ? make_petsc_solver(settings_.linear, LinearSystem::thermo_mechanical, nd_)
              : settings_.linear_solver == TmLinearSolver::sparse_lu
                  ? make_sparse_lu_solver()
                  : make_bicgstab_ilut_solver(settings_.bicgstab_tolerance);
  Eigen::VectorXd x;
  if (!linear_->solve(K, rhs, x, same_pattern))
    throw Error(fmt::format("OTM thermo-mechanical step at t = {:g} s: {} (Newton iteration {})", time_,
                            petsc ? fmt::format("the linear solve ({}) did not converge", linear_->describe())
                            : settings_.linear_solver == TmLinearSolver::sparse_lu
                                ? std::string("SparseLU factorisation of the Jacobian failed")
                                : std::string("BiCGSTAB did not converge"),
                            iteration),
                ErrorKind::physics);
  return x;
}

const LinearSolveStats& ThermoMechanicalSolver::linear_stats() const { return linear_.stats(); }

std::string ThermoMechanicalSolver::linear_description() const { return linear_.describe("none yet"); }

double ThermoMechanicalSolver::commit(double dt, const Eigen::VectorXd& x, std::span<const double> power) {
  require(x.size() == static_cast<Eigen::Index>(dof_count()),
          "ThermoMechanicalSolver::commit: wrong unknown vector size");
  const std::size_t nn = d_.nodes.size(), np = d_.points.size();
  // Dirichlet heat from the unconstrained residual, then points, nodes, rebuild.
  const bool thermal = nd_ == 4;
  if (thermal) {
    Eigen::VectorXd ru;
    evaluate(dt, x, ru, nullptr, power, false);
    // By cause: the reaction of the Dirichlet rows is heat supplied through the boundary; what is
    // left on the free rows is the Newton residual (heat the discrete balance did not place).
    double qd = 0.0, qr = 0.0;
    for (std::size_t a = 0; a < nn; ++a)
      (fixed_t_[a] ? qd : qr) += ru(static_cast<Eigen::Index>(nd_ * a + 3));
    ledger_.dirichlet += qd * dt;
    ledger_.residual += qr * dt;
    // Σ P_p Δt. A point removed in an earlier substep of this step (the stepper holds the step's powers
    // over its substeps) takes no power in the residual (evaluate): what the laser gave it heated
    // matter that has left, and leaves with it.
    for (std::size_t p = 0; p < power.size(); ++p) {
      const double e = power[p] * dt;
      ledger_.absorbed += e;
      if (removed_[p]) (removed_[p] == kEjected ? ledger_.ejected : ledger_.vaporised) += e;
    }
  }
  LocalVector w;
  const SurfaceFluxSettings& sfs = settings_.surface_fluxes;
  const bool fluxes = sfs.any() && !pm_.surface.empty();
  std::vector<double> mass_loss(sfs.evaporation && fluxes ? np : 0, 0.0);
  for (std::size_t p = 0; p < np; ++p) {
    if (removed_[p]) continue;
    Eigen::Matrix3d dF;
    Eigen::Vector3d du, G;
    double th;
    gather_point(p, x, thermal, dF, th, G, &du);
    if (thermal) {
      LocalContext ctx;
      ctx.F_n = pm_.F[p];
      ctx.volume_n = d_.points.volume[p];
      ctx.dt = dt;
      ctx.theta_n = d_.points.temperature[p];
      local_response(mp_, ctx, local_variables(dF, th, G), w, nullptr);
      ledger_.structural += w(9) * dt;
    }
    if (fluxes && takes_surface_fluxes(p)) {
      // The surface heat of the converged step, by cause (the same rates the residual held).
      LocalContext ctx;
      ctx.F_n = pm_.F[p];
      ctx.surface = true;
      ctx.area_n = pm_.area[p];
      ctx.normal_n = pm_.normal[p];
      const SurfacePointRates q = surface_rates(mp_, sfs, ctx, local_variables(dF, th, G));
      if (thermal) {
        ledger_.evaporated += q.evaporation * dt;
        ledger_.surface_loss += q.losses * dt;
      }
      if (!mass_loss.empty()) mass_loss[p] = q.mass * dt;
    }
    const double jd = dF.determinant();
    const Eigen::Matrix3d tau = kirchhoff_stress(mp_, pm_.F[p], dF, th, dt);
    pm_.F[p] = dF * pm_.F[p];
    const double J = pm_.F[p].determinant();
    pm_.cauchy[p] = tau / J;
    if (liquid_fraction(mp_, th) >= 1.0) pm_.F[p] = std::cbrt(J) * Eigen::Matrix3d::Identity();
    if (!pm_.surface.empty() && pm_.surface[p]) {
      const Eigen::Vector3d v = dF.inverse().transpose() * pm_.normal[p];
      pm_.area[p] *= jd * v.norm();
      pm_.normal[p] = v.normalized();
    }
    d_.points.positions[p] += Vec3{du(0), du(1), du(2)};
    d_.points.volume[p] *= jd;
    d_.points.density[p] = d_.points.mass[p] / d_.points.volume[p];
    d_.points.temperature[p] = th;
  }
  std::vector<Vec3> momentum(nn);
  std::vector<double> energy(nn, 0.0);
  double umax = 0.0;
  for (std::size_t a = 0; a < nn; ++a) {
    const auto b = static_cast<Eigen::Index>(nd_ * a);
    const Vec3 u{x(b), x(b + 1), x(b + 2)};
    umax = std::max(umax, norm(u));
    velocity_[a] = u / dt;
    momentum[a] = mass_[a] * velocity_[a];
    d_.nodes.positions[a] += u;
    if (thermal) d_.nodes.temperature[a] = x(b + 3);
    energy[a] = mass_[a] * material_.enthalpy(d_.nodes.temperature[a]);
  }
  invalidate_assembly_cache();  // the points and nodes have moved
  removed_now_.clear();
  if (!mass_loss.empty()) evaporate_mass(mass_loss, momentum, energy);
  if (settings_.remove_vaporised && settings_.rebuild_shape_functions)
    remove_vaporised_points(momentum, energy);
  if (settings_.eject_detached && settings_.detach_distance > 0.0 && settings_.rebuild_shape_functions)
    eject_distant_points(momentum, energy);
  if (settings_.rebuild_shape_functions)
    rebuild_and_remap(std::move(momentum), std::move(energy));  // may eject
  if (!removed_now_.empty()) extend_surface();
  for (std::size_t a = 0; a < d_.nodes.size(); ++a)  // (re-seeding may have changed the count)
    for (int i = 0; i < 3; ++i)
      if (fixed_u_[a] && dof_is_fixed(a, i)) velocity_[a][i] = 0.0;
  if (thermal) ledger_.stored = stored_heat() - initial_stored_;
  time_ += dt;
  return umax;
}

void ThermoMechanicalSolver::set_enlarge(double enlarge) {
  require(enlarge >= 1.0, "ThermoMechanicalSolver::set_enlarge: the enlarge factor must be at least 1");
  settings_.lme.enlarge = enlarge;
  const std::size_t nn = d_.nodes.size();
  std::vector<Vec3> momentum(nn);
  std::vector<double> energy(nn);
  for (std::size_t a = 0; a < nn; ++a) {
    momentum[a] = mass_[a] * velocity_[a];
    energy[a] = mass_[a] * material_.enthalpy(d_.nodes.temperature[a]);
  }
  removed_now_.clear();
  try {
    rebuild_and_remap(std::move(momentum), std::move(energy));
    if (!removed_now_.empty()) extend_surface();
  } catch (const Error& e) {
    throw TmStateError(fmt::format("OTM: the LME functions could not be rebuilt with enlarge factor {:g}: {}",
                                   enlarge, e.what()),
                       ErrorKind::physics);
  }
  if (nd_ == 4) ledger_.stored = stored_heat() - initial_stored_;
}

Vec3 ThermoMechanicalSolver::momentum() const {
  Vec3 s{0, 0, 0};
  for (std::size_t a = 0; a < mass_.size(); ++a) s += mass_[a] * velocity_[a];
  return s;
}

double ThermoMechanicalSolver::kinetic_energy() const {
  double e = 0.0;
  if (settings_.mass == MassMatrix::lumped) {
    for (std::size_t a = 0; a < mass_.size(); ++a) e += 0.5 * mass_[a] * norm2(velocity_[a]);
    return e;
  }
  std::vector<Vec3> vl;
  const std::vector<Eigen::MatrixXd>* hourglass =
      settings_.mass == MassMatrix::affine ? &hourglass_matrices() : nullptr;
  for (std::size_t p = 0; p < sf_.size(); ++p) {
    if (removed_[p]) continue;
    const std::size_t o = sf_.offsets[p], n = sf_.neighbours(p);
    Vec3 v{0, 0, 0};
    for (std::size_t k = o; k < o + n; ++k) v += sf_.values[k] * velocity_[sf_.nodes[k]];
    e += 0.5 * d_.points.mass[p] * norm2(v);
    if (settings_.mass == MassMatrix::affine) {
      vl.resize(n);
      for (std::size_t m = 0; m < n; ++m) vl[m] = velocity_[sf_.nodes[o + m]];
      const Eigen::MatrixXd& S = (*hourglass)[p];
      for (int i = 0; i < 3; ++i) {
        Eigen::VectorXd c(static_cast<Eigen::Index>(n));
        for (std::size_t m = 0; m < n; ++m) c(static_cast<Eigen::Index>(m)) = vl[m][i];
        e += 0.5 * d_.points.mass[p] * c.dot(S * c);
      }
    }
  }
  return e;
}

double ThermoMechanicalSolver::surface_energy() const {
  double e = 0.0;
  for (std::size_t p = 0; p < pm_.surface.size(); ++p)
    if (pm_.surface[p]) e += surface_tension(mp_, d_.points.temperature[p]) * pm_.area[p];
  return e;
}

double ThermoMechanicalSolver::stored_heat() const {
  double e = 0.0;
  for (std::size_t a = 0; a < mass_.size(); ++a) e += mass_[a] * material_.enthalpy(d_.nodes.temperature[a]);
  return e;
}

double ThermoMechanicalSolver::mean_pressure() const {
  double s = 0.0, v = 0.0;
  for (std::size_t p = 0; p < d_.points.size(); ++p) {
    if (removed_[p]) continue;
    s += d_.points.volume[p] * (-pm_.cauchy[p].trace() / 3.0);
    v += d_.points.volume[p];
  }
  return s / v;
}

namespace {
template <class M>
std::vector<double> flatten(const std::vector<M>& v) {
  constexpr auto n = static_cast<std::size_t>(M::SizeAtCompileTime);
  std::vector<double> out(v.size() * n);
  for (std::size_t i = 0; i < v.size(); ++i) std::copy(v[i].data(), v[i].data() + n, out.begin() + i * n);
  return out;
}
template <class M>
std::vector<M> unflatten(const std::vector<double>& f, std::size_t count) {
  constexpr auto n = static_cast<std::size_t>(M::SizeAtCompileTime);
  if (f.size() != count * n) throw Error("checkpoint: truncated or corrupt data");
  std::vector<M> v(count);
  for (std::size_t i = 0; i < count; ++i) std::copy(f.begin() + i * n, f.begin() + (i + 1) * n, v[i].data());
  return v;
}
}  // namespace

void ThermoMechanicalSolver::serialize(BinaryWriter& w) const {
  w.put_string("otm_thermo_mechanical_solver_3");  // 3: point masses (evaporation) and surface-flux ledger
  w.put<std::uint64_t>(d_.points.size());
  w.put_vector(d_.nodes.positions);
  w.put_vector(d_.nodes.reference_positions);
  w.put_vector(d_.nodes.temperature);
  w.put_vector(d_.nodes.fixed);
  w.put_vector(d_.points.positions);
  w.put_vector(d_.points.mass);
  w.put_vector(d_.points.volume);
  w.put_vector(d_.points.density);
  w.put_vector(d_.points.temperature);
  w.put_vector(flatten(pm_.F));
  w.put_vector(pm_.initial_volume);
  w.put_vector(pm_.surface);
  w.put_vector(pm_.area);
  w.put_vector(flatten(pm_.normal));
  w.put_vector(flatten(pm_.cauchy));
  w.put_vector(velocity_);
  w.put_vector(fixed_u_);
  w.put_vector(fixed_t_);
  w.put_vector(fixed_value_t_);
  w.put(ledger_);
  w.put_vector(removed_);
  w.put<std::uint64_t>(vaporised_count_);
  w.put<std::uint64_t>(ejected_count_);
  w.put<std::uint64_t>(reseed_count_);
  w.put(initial_stored_);
  w.put(time_);
  w.put(settings_.lme.enlarge);
}

void ThermoMechanicalSolver::restore(BinaryReader& r) {
  if (r.get_string() != "otm_thermo_mechanical_solver_3")
    throw Error(
        "checkpoint: no OTM thermo-mechanical solver state of this version (checkpoints written before the "
        "surface fluxes of issue 18 cannot be resumed)");
  const std::size_t np = d_.points.size();
  if (r.get<std::uint64_t>() != np)
    throw Error("checkpoint: the OTM discretisation differs from the scenario's");
  const auto sized = [&](auto v, std::size_t n) {
    if (v.size() != n) throw Error("checkpoint: truncated or corrupt data");
    return v;
  };
  Nodes nodes;
  nodes.positions = r.get_vector<Vec3>();
  const std::size_t nn = nodes.positions.size();
  nodes.reference_positions = sized(r.get_vector<Vec3>(), nn);
  nodes.temperature = sized(r.get_vector<double>(), nn);
  nodes.fixed = sized(r.get_vector<std::uint8_t>(), nn);
  MaterialPoints points = d_.points;
  points.positions = sized(r.get_vector<Vec3>(), np);
  points.mass = sized(r.get_vector<double>(), np);  // evaporation changes them
  points.volume = sized(r.get_vector<double>(), np);
  points.density = sized(r.get_vector<double>(), np);
  points.temperature = sized(r.get_vector<double>(), np);
  PointMechanics pm;
  pm.F = unflatten<Eigen::Matrix3d>(r.get_vector<double>(), np);
  pm.initial_volume = sized(r.get_vector<double>(), np);
  pm.surface = r.get_vector<std::uint8_t>();
  pm.area = sized(r.get_vector<double>(), pm.surface.size());
  pm.normal = unflatten<Eigen::Vector3d>(r.get_vector<double>(), pm.surface.size());
  pm.cauchy = unflatten<Eigen::Matrix3d>(r.get_vector<double>(), np);
  if (!pm.surface.empty() && pm.surface.size() != np) throw Error("checkpoint: truncated or corrupt data");
  auto velocity = sized(r.get_vector<Vec3>(), nn);
  auto fixed_u = sized(r.get_vector<std::uint8_t>(), nn);
  auto fixed_t = sized(r.get_vector<std::uint8_t>(), nn);
  auto fixed_value = sized(r.get_vector<double>(), nn);
  const auto ledger = r.get<TmLedger>();
  auto removed = sized(r.get_vector<std::uint8_t>(), np);
  const auto vaporised = r.get<std::uint64_t>(), ejected = r.get<std::uint64_t>(),
             reseeds = r.get<std::uint64_t>();
  const double initial_stored = r.get<double>(), time = r.get<double>(), enlarge = r.get<double>();
  if (!(enlarge >= 1.0)) throw Error("checkpoint: truncated or corrupt data");
  // All read: commit to the state, then the LME functions of this configuration.
  d_.nodes = std::move(nodes);
  d_.points = std::move(points);
  pm_ = std::move(pm);
  velocity_ = std::move(velocity);
  fixed_u_ = std::move(fixed_u);
  fixed_t_ = std::move(fixed_t);
  fixed_value_t_ = std::move(fixed_value);
  ledger_ = ledger;
  removed_ = std::move(removed);
  vaporised_count_ = vaporised;
  ejected_count_ = ejected;
  reseed_count_ = reseeds;
  initial_stored_ = initial_stored;
  time_ = time;
  settings_.lme.enlarge = enlarge;
  sf_ = build_shape_functions(d_.points.positions, d_.nodes.positions, d_.spacing, settings_.lme, removed_);
  invalidate_assembly_cache();
  update_masses();
}

}  // namespace slmsim::otm