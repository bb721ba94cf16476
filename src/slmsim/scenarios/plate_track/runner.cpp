// One laser track on a bare plate (kind = "plate_track"; issue 17; docs/plate_track.md).
//
// Stages: 1. the half plate y ≥ 0 (the track's plane is a symmetry plane: the OTM's natural boundary
// condition is zero flux, so it needs nothing) on a uniform lattice (the LME functions take one
// spacing, so no grading), LME shape functions, the OTM thermal solver; 2. the surface quadrature, one
// point per top cell just below its centre, each carrying the energy of the moving Gaussian over its
// cell (exact erf integral in space, 5-point Gauss–Legendre over the step in time); 3. the loop;
// 4. the melt pool measured on probe grids (pool.hpp) at every series row; with constant
// properties and no latent heat the Eagar–Tsai pool (analytic/eagar_tsai.hpp) for the same beam and
// time; outputs: series.csv, melt_pool.csv, the final sections (top_view.csv, long_section.csv,
// cross_section.csv), points.pvd/VTU, summary.json, and the figures of tools/plot_plate_track.py.
// A Stepper of the one time loop (time_loop.hpp): checkpoints, restart, progress and the failure path
// (a last row, diagnostic.vtu, a checkpoint of the failing state) are the loop's.
#include "slmsim/scenarios/plate_track/runner.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <ctime>
#include <fstream>
#include <numbers>

#include "slmsim/analytic/eagar_tsai.hpp"
#include "slmsim/core/progress.hpp"
#include "slmsim/io/output.hpp"
#include "slmsim/io/solver_settings.hpp"
#include "slmsim/otm/discretisation.hpp"
#include "slmsim/otm/lme.hpp"
#include "slmsim/otm/thermal_solver.hpp"
#include "slmsim/scenarios/plate_track/pool.hpp"
#include "slmsim/scenarios/plate_track/settings.hpp"
#include "slmsim/scenarios/time_loop.hpp"

namespace slmsim::scenarios {

namespace {

constexpr double kInset = 1e-3;  // × h: surface quadrature points and probes lie this far inside the faces

// ∫ over [a, b] of the unit 1-D Gaussian of standard deviation σ centred at c.
double gauss_interval(double a, double b, double c, double sigma) {
  const double s = std::numbers::sqrt2 * sigma;
  return 0.5 * (std::erf((b - c) / s) - std::erf((a - c) / s));
}

// Writes a section of probe temperatures as CSV (a, b, temperature[, eagar_tsai]).
void write_section(const std::filesystem::path& file, const std::string& a, const std::string& b,
                   const std::vector<std::array<double, 2>>& at, const std::vector<double>& t,
                   const std::vector<double>& reference) {
  std::string s = a + "," + b + ",temperature" + (reference.empty() ? "" : ",eagar_tsai") + "\n";
  for (std::size_t q = 0; q < at.size(); ++q) {
    s += fmt::format("{:.9g},{:.9g},{:.9g}", at[q][0], at[q][1], t[q]);
    if (!reference.empty()) s += fmt::format(",{:.9g}", reference[q]);
    s += "\n";
  }
  io::write_file_atomic(file, s);
}

// The final sections: the top surface (x, y), the symmetry plane (x, z), and the cross-section (y, z)
// through the deepest point, with the Eagar–Tsai field beside them for constant properties.
void write_final_sections(const io::PlateTrackSettings& o, const RunOptions& opt, const PoolProbes& probes,
                          const PoolSize& pool, const otm::Discretisation& d,
                          analytic::EagarTsaiParameters et) {
  const double h = o.spacing, half_width = 0.5 * o.width;
  const double x_beam = o.start + o.speed * o.end_time;
  et.duration = o.end_time;
  const auto et_at = [&](double x, double y, double z) {
    return analytic::eagar_tsai_temperature(et, x - x_beam, y, z, 1e-8);
  };
  {
    std::vector<std::array<double, 2>> at;
    std::vector<double> ref;
    for (const Vec3& q : probes.top_points()) {
      at.push_back({q.x, q.y});
      if (o.constant_properties) ref.push_back(et_at(q.x, q.y, 0.0));
    }
    write_section(opt.out_dir / "top_view.csv", "x", "y", at, probes.top(), ref);
    at.clear();
    ref.clear();
    for (const Vec3& q : probes.side_points()) {
      at.push_back({q.x, -q.z});
      if (o.constant_properties) ref.push_back(et_at(q.x, 0.0, -q.z));
    }
    write_section(opt.out_dir / "long_section.csv", "x", "depth", at, probes.side(), ref);
    // Cross-section at the deepest point (or the beam if nothing melted).
    const double xc = pool.depth > 0.0 ? pool.depth_at : x_beam;
    std::vector<Vec3> cross;
    const double dq = o.probe_spacing * h;
    for (double z = kInset * h; z <= o.depth - kInset * h; z += dq)
      for (double y = kInset * h; y <= half_width - kInset * h; y += dq) cross.push_back({xc, y, -z});
    const otm::ShapeFunctions sfc = otm::build_shape_functions(cross, d.nodes.positions, h, o.lme);
    std::vector<double> tc(cross.size());
    at.clear();
    ref.clear();
    for (std::size_t q = 0; q < cross.size(); ++q) {
      tc[q] = sfc.interpolate(q, d.nodes.temperature);
      at.push_back({cross[q].y, -cross[q].z});
      if (o.constant_properties) ref.push_back(et_at(xc, cross[q].y, -cross[q].z));
    }
    write_section(opt.out_dir / "cross_section.csv", "y", "depth", at, tc, ref);
  }
}

// Steadiness of the pool and, for constant properties, the Eagar–Tsai pool at the same time and steady.
void summarise_pool(io::Summary& sum, const io::PlateTrackSettings& o, const PoolSize& pool,
                    const std::vector<std::array<double, 4>>& pool_history, const analytic::MeltPool& et_pool,
                    analytic::EagarTsaiParameters et) {
  // Steadiness: the largest relative change of each dimension over the last fifth of the run.
  {
    std::array<double, 3> change{0, 0, 0};
    for (const auto& r : pool_history)
      if (r[0] >= 0.8 * o.end_time)
        for (int k = 0; k < 3; ++k) {
          const double ref = pool_history.back()[k + 1];
          if (ref > 0) change[k] = std::max(change[k], std::abs(r[k + 1] - ref) / ref);
        }
    sum.set("result.melt_pool.change_last_fifth.length", change[0]);
    sum.set("result.melt_pool.change_last_fifth.width", change[1]);
    sum.set("result.melt_pool.change_last_fifth.depth", change[2]);
  }
  if (o.constant_properties) {
    et.duration = std::numeric_limits<double>::infinity();
    const analytic::MeltPool steady = analytic::eagar_tsai_melt_pool(et, o.melt_temperature);
    sum.set("result.eagar_tsai.length", et_pool.extent.length);
    sum.set("result.eagar_tsai.width", et_pool.extent.width);
    sum.set("result.eagar_tsai.depth", et_pool.extent.depth);
    sum.set("result.eagar_tsai.steady_length", steady.extent.length);
    sum.set("result.eagar_tsai.steady_width", steady.extent.width);
    sum.set("result.eagar_tsai.steady_depth", steady.extent.depth);
    const auto rel = [](double a, double b) { return b > 0 ? a / b - 1.0 : 0.0; };
    sum.set("result.eagar_tsai.error_length", rel(pool.length, et_pool.extent.length));
    sum.set("result.eagar_tsai.error_width", rel(pool.width, et_pool.extent.width));
    sum.set("result.eagar_tsai.error_depth", rel(pool.depth, et_pool.extent.depth));
    sum.set("result.eagar_tsai.steady_error_length", rel(pool.length, steady.extent.length));
    sum.set("result.eagar_tsai.steady_error_width", rel(pool.width, steady.extent.width));
    sum.set("result.eagar_tsai.steady_error_depth", rel(pool.depth, steady.extent.depth));
    sum.set("result.eagar_tsai.diffusivity", et.diffusivity);
  }
}

// ∫ over each top cell of the moving Gaussian, averaged over a step by 5-point Gauss–Legendre in time.
constexpr std::array<double, 5> kGaussX{0.04691007703066800, 0.23076534494715845, 0.5, 0.76923465505284155,
                                        0.95308992296933200};
constexpr std::array<double, 5> kGaussW{0.11846344252809454, 0.23931433524968324, 0.28444444444444444,
                                        0.23931433524968324, 0.11846344252809454};

otm::Discretisation plate_discretisation(const io::PlateTrackSettings& o) {
  otm::GeneratorSettings g;
  g.spacing = o.spacing;
  g.subsamples = 1;  // the plate's faces lie on lattice planes: every cell is full
  g.density = o.material.density(o.initial_temperature);
  g.initial_temperature = o.initial_temperature;
  g.origin = {0, 0, 0};
  return otm::generate(otm::box_body({0, 0, -o.depth}, {o.length, 0.5 * o.width, 0}), g);
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

class PlateTrackStepper final : public FixedStepper {
 public:
  PlateTrackStepper(const io::Scenario& sc, const RunOptions& opt);

  std::vector<std::string> columns() const override {
    return {"time",      "beam_x",          "emitted",           "absorbed",     "stored_change",
            "imbalance", "max_temperature", "newton_iterations", "cg_iterations"};
  }
  void advance() override;
  // A row of series.csv; it also measures the pool (a row of melt_pool.csv).
  std::vector<double> row(double t) override;
  Frame frame() override {  // views of the state: the frame is streamed, not copied
    Frame f{d_.points.positions, {}};
    f.values("temperature", d_.points.temperature);
    f.values("peak_temperature", peak_temperature_);
    f.scalar(
        "melted", [this](std::size_t p) { return peak_temperature_[p] >= o_.melt_temperature ? 1.0 : 0.0; },
        true);
    return f;
  }
  void visit(StateVisitor& v) override {
    v.check(np_, "material points");
    v.object(solver_);
    v.vector(peak_temperature_, np_);
    v(emitted_);
    v(max_temperature_);
    v(pool_);
    v(et_pool_);
    v.vector(pool_history_);
    v(newton_row_);
    v(cg_row_);
    v(newton_total_);
    v(cg_total_);
    v(newton_max_);
    v(seconds_thermal_);
    v.object(pool_series_);
    v.outputs();
  }
  std::string resumed_message() const override {
    return fmt::format("resumed at step {} (t = {:g} s, beam at x = {:g} m)", step_, time(), beam_x(time()));
  }
  std::string progress_note() override {
    return fmt::format("pool {:.0f} × {:.0f} × {:.0f} µm", pool_.length * 1e6, pool_.width * 1e6,
                       pool_.depth * 1e6);
  }
  FailurePolicy on_failure(const Error&) override {
    pool_series_.flush();
    return {true, false, false};  // the last row and diagnostic.vtu at the end of the failed step
  }
  std::string failure_message(const Error& e, const std::filesystem::path& diagnostic,
                              const std::filesystem::path&) override {
    return fmt::format("{}; the failing state is in {}", e.what(), diagnostic.string());
  }
  io::Summary summary(const LoopOutputs& out, long long steps_done, double failure_time) override;

 private:
  double beam_x(double t) const { return o_.start + o_.speed * t; }
  void set_flux(double t);  // the mean absorbed flux over [t, t + Δt] at the surface points (W/m²)

  const io::PlateTrackSettings& o_;
  const RunClock clock_;
  const double h_;
  const std::size_t nx_, ny_;
  otm::Discretisation d_;
  double setup_shape_ = 0.0, setup_probes_ = 0.0;
  otm::ShapeFunctions sf_;
  otm::ThermalSolver solver_;
  std::size_t np_;
  otm::SurfaceQuadrature surface_;
  std::vector<double> flux_, gy_;
  double absorbed_power_;
  PoolProbes probes_;
  analytic::EagarTsaiParameters et_;
  io::CsvSeries pool_series_;
  // State (checkpointed).
  std::vector<double> peak_temperature_;
  double emitted_ = 0.0, max_temperature_;
  PoolSize pool_;
  analytic::MeltPool et_pool_;
  std::vector<std::array<double, 4>> pool_history_;  // time, length, width, depth
  int newton_row_ = 0, cg_row_ = 0, newton_total_ = 0, cg_total_ = 0, newton_max_ = 0;
  double seconds_thermal_ = 0.0;
};

std::vector<std::string> pool_columns(const io::PlateTrackSettings& o) {
  std::vector<std::string> c{"time",  "beam_x", "length", "width",
                             "depth", "front",  "rear",   "melt_temperature"};
  if (o.constant_properties)
    for (const char* e : {"eagar_tsai_length", "eagar_tsai_width", "eagar_tsai_depth"}) c.push_back(e);
  return c;
}

PlateTrackStepper::PlateTrackStepper(const io::Scenario& sc, const RunOptions& opt)
    : FixedStepper(sc, opt, "points", sc.settings<io::PlateTrackSettings>().dt,
                   sc.settings<io::PlateTrackSettings>().end_time),
      o_(sc.settings<io::PlateTrackSettings>()),
      h_(o_.spacing),
      nx_(static_cast<std::size_t>(std::llround(o_.length / h_))),
      ny_(static_cast<std::size_t>(std::llround(0.5 * o_.width / h_))),
      // 1. Discretisation (timed: the shape functions and the probes are most of the set-up).
      d_(plate_discretisation(o_)),
      sf_([&] {
        const auto t0 = std::chrono::steady_clock::now();
        auto sf = otm::build_shape_functions(d_.points.positions, d_.nodes.positions, h_, o_.lme);
        setup_shape_ = seconds_since(t0);
        return sf;
      }()),
      solver_(d_, sf_, o_.material, o_.solver),
      np_(d_.points.size()),
      absorbed_power_(o_.absorptivity * o_.power),
      probes_([&] {
        const auto t0 = std::chrono::steady_clock::now();
        PoolProbes p(o_.length, 0.5 * o_.width, o_.depth, o_.probe_spacing * h_, kInset * h_,
                     d_.nodes.positions, h_, o_.lme);
        setup_probes_ = seconds_since(t0);
        return p;
      }()),
      pool_series_(opt.out_dir / "melt_pool.csv", pool_columns(o_)),
      peak_temperature_(np_, o_.initial_temperature),
      max_temperature_(o_.initial_temperature) {
  solver_.set_throw_on_failure(false);
  spdlog::info("plate_track: {} nodes, {} material points (h = {:g} m)", d_.nodes.size(), np_, h_);
  // 2. Surface quadrature: one point per top cell.
  for (std::size_t j = 0; j < ny_; ++j)
    for (std::size_t i = 0; i < nx_; ++i) {
      surface_.points.push_back({(i + 0.5) * h_, (j + 0.5) * h_, -kInset * h_});
      surface_.normals.push_back({0, 0, 1});
      surface_.areas.push_back(h_ * h_);
    }
  solver_.set_surface(surface_, o_.lme);
  flux_.assign(surface_.points.size(), 0.0);
  gy_.resize(ny_);
  for (std::size_t j = 0; j < ny_; ++j) gy_[j] = gauss_interval(j * h_, (j + 1) * h_, 0.0, o_.sigma());
  // 3. The Eagar–Tsai reference.
  et_.power = absorbed_power_;
  et_.speed = o_.speed;
  et_.sigma = o_.sigma();
  et_.conductivity = o_.material.conductivity(o_.initial_temperature);
  et_.diffusivity = et_.conductivity / (o_.material.density(o_.initial_temperature) *
                                        o_.material.specific_heat(o_.initial_temperature));
  et_.ambient = o_.initial_temperature;
}

void PlateTrackStepper::set_flux(double t) {
  std::fill(flux_.begin(), flux_.end(), 0.0);
  for (std::size_t i = 0; i < nx_; ++i) {
    double gx = 0.0;
    for (int k = 0; k < 5; ++k)
      gx += kGaussW[k] * gauss_interval(i * h_, (i + 1) * h_, beam_x(t + kGaussX[k] * dt_), o_.sigma());
    if (gx < 1e-300) continue;
    for (std::size_t j = 0; j < ny_; ++j) flux_[j * nx_ + i] = absorbed_power_ * gx * gy_[j] / (h_ * h_);
  }
}

void PlateTrackStepper::advance() {
  const double t = time();
  set_flux(t);
  const auto t0 = std::chrono::steady_clock::now();
  const auto rep = solver_.step(dt_, {}, flux_);
  seconds_thermal_ += seconds_since(t0);
  if (!rep.converged)
    throw Error(fmt::format("plate_track: step {} (t = {:g} s): Newton did not converge in {} iterations "
                            "(max |ΔΘ| = {:g} K, residual {:g} W at node {})",
                            step_ + 1, t, rep.newton_iterations, rep.max_temperature_change, rep.residual,
                            rep.worst_node),
                ErrorKind::physics);
  emitted_ += 0.5 * o_.power * dt_;  // into the simulated half
  for (std::size_t p = 0; p < np_; ++p) {
    peak_temperature_[p] = std::max(peak_temperature_[p], d_.points.temperature[p]);
    max_temperature_ = std::max(max_temperature_, d_.points.temperature[p]);
  }
  newton_row_ += rep.newton_iterations;
  cg_row_ += rep.linear_iterations;
  newton_total_ += rep.newton_iterations;
  cg_total_ += rep.linear_iterations;
  newton_max_ = std::max(newton_max_, rep.newton_iterations);
  ++step_;
}

std::vector<double> PlateTrackStepper::row(double t_loop) {
  const double t = finished() ? time() : t_loop;  // the last row at steps · Δt (time.end: the last frame)
  const auto& L = solver_.ledger();
  std::vector<double> r{t,
                        beam_x(t),
                        emitted_,
                        L.neumann,
                        L.stored,
                        L.imbalance(),
                        max_temperature_,
                        static_cast<double>(newton_row_),
                        static_cast<double>(cg_row_)};
  newton_row_ = cg_row_ = 0;
  pool_ = probes_.measure(d_.nodes.temperature, o_.melt_temperature);
  std::vector<double> p{t,           beam_x(t),   pool_.length, pool_.width,
                        pool_.depth, pool_.front, pool_.rear,   o_.melt_temperature};
  if (o_.constant_properties) {
    if (t > 0.0) {
      et_.duration = t;
      et_pool_ = analytic::eagar_tsai_melt_pool(et_, o_.melt_temperature);
    }
    p.insert(p.end(), {et_pool_.extent.length, et_pool_.extent.width, et_pool_.extent.depth});
  }
  pool_series_.add_row(p);
  pool_history_.push_back({t, pool_.length, pool_.width, pool_.depth});
  return r;
}

io::Summary PlateTrackStepper::summary(const LoopOutputs& out, long long steps_done, double) {
  pool_series_.flush();
  // 5. Final sections.
  const double x_beam = beam_x(o_.end_time);
  write_final_sections(o_, opt_, probes_, pool_, d_, et_);
  // 6. Summary.
  io::Summary sum;
  describe_run(sum, sc_, opt_);
  sum.set("discretisation.nodes", d_.nodes.size());
  sum.set("discretisation.material_points", np_);
  sum.set("discretisation.spacing", h_);
  sum.set("discretisation.surface_points", surface_.points.size());
  sum.set("discretisation.probes", probes_.size());
  sum.set("discretisation.mean_neighbours", static_cast<double>(sf_.nodes.size()) / static_cast<double>(np_));
  const auto& L = solver_.ledger();
  sum.set("energy.emitted", emitted_);
  sum.set("energy.absorbed", L.neumann);
  sum.set("energy.absorbed_expected_half_plate", 0.5 * absorbed_power_ * o_.end_time);
  sum.set("energy.stored_change", L.stored);
  sum.set("energy.balance_error", L.imbalance());
  sum.set("energy.balance_error_relative", L.neumann > 0 ? L.imbalance() / L.neumann : 0.0);
  sum.set("result.material", o_.material_name);
  sum.set("result.constant_properties", o_.constant_properties);
  sum.set("result.melt_temperature", o_.melt_temperature);
  sum.set("result.absorbed_power", absorbed_power_);
  sum.set("result.beam_end_x", x_beam);
  sum.set("result.max_temperature", max_temperature_);
  sum.set("result.melt_pool.length", pool_.length);
  sum.set("result.melt_pool.width", pool_.width);
  sum.set("result.melt_pool.depth", pool_.depth);
  sum.set("result.melt_pool.front_from_beam", pool_.front - x_beam);
  sum.set("result.melt_pool.rear_from_beam", pool_.rear - x_beam);
  summarise_pool(sum, o_, pool_, pool_history_, et_pool_, et_);
  sum.set("result.steps", static_cast<std::int64_t>(steps_done));
  sum.set("result.newton_iterations", newton_total_);
  sum.set("result.max_newton_iterations", newton_max_);
  sum.set("result.cg_iterations", cg_total_);
  io::summarise_linear_solver(sum, o_.solver.linear, solver_.linear_stats(), solver_.linear_description());
  sum.set("timing.setup_shape_functions", setup_shape_);
  sum.set("timing.setup_probes", setup_probes_);
  sum.set("timing.thermal_seconds", seconds_thermal_);
  sum.set("timing.per_step_thermal", seconds_thermal_ / static_cast<double>(std::max(steps_done, 1LL)));
  describe_run_time(sum, steps_done, clock_);
  sum.set("output.frames", out.frames.frames());
  if (sc_.output.vtu) sum.set("output.pvd", out.frames.basename() + ".pvd");
  sum.set("output.series", "series.csv");
  sum.set("output.melt_pool", "melt_pool.csv");
  if (sc_.output.plot && run_plot_tool("plot_plate_track.py", opt_.out_dir / "melt_pool.csv",
                                       opt_.out_dir / "melt_pool.png", "plate_track: " + sc_.title))
    sum.set("output.plot", "melt_pool.png");
  render_picture(sum, sc_, opt_);
  return sum;
}

}  // namespace

io::Summary run_plate_track(const io::Scenario& sc, const RunOptions& opt) {
  return run_stepper<PlateTrackStepper>(sc, opt);
}

}  // namespace slmsim::scenarios
