#include "slmsim/laser/ray_tracer.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>

#include "slmsim/core/constants.hpp"
#include "slmsim/core/error.hpp"
#include "slmsim/laser/ray_tracer_internal.hpp"

namespace slmsim::laser {

using detail::inf;
using detail::sum_block;

namespace {

bool box_holds(const Box& outer, const Box& inner) {
  return !outer.empty() && !inner.empty() && outer.lo.x <= inner.lo.x && outer.lo.y <= inner.lo.y &&
         outer.lo.z <= inner.lo.z && outer.hi.x >= inner.hi.x && outer.hi.y >= inner.hi.y &&
         outer.hi.z >= inner.hi.z;
}

}  // namespace

RayTracer::RayTracer(const RayTracerSettings& settings) : settings_(settings) {
  require(settings_.set_interval > 0.0 && std::isfinite(settings_.set_interval),
          "ray-set interval must be > 0 s");
  require(settings_.rays_per_set < (std::size_t{1} << 32), "rays per set must be < 2^32");
  require(settings_.speed_reduction >= 0.0 && std::isfinite(settings_.speed_reduction),
          "ray speed reduction k_reduce must be >= 0 (0 = instantaneous)");
  require(
      settings_.speed_reduction == 0.0 || settings_.speed_reduction >= 1.0,
      "ray speed reduction k_reduce must be >= 1 (rays cannot be faster than light) or 0 (instantaneous)");
  require(settings_.min_energy_fraction >= 0.0 && settings_.min_energy_fraction < 1.0,
          "minimum ray energy fraction must lie in [0, 1)");
  require(settings_.max_hits_per_ray >= 1, "max hits per ray must be >= 1");
  require(settings_.domain_margin >= 0.0, "domain margin must be >= 0");
  require(settings_.down_map_rays_per_absorber >= 0.0, "down-map threshold must be >= 0 rays per absorber");
  validate(settings_.reflectance);
  domain_given_ = !settings_.domain.empty();
  domain_ = settings_.domain;
}

void RayTracer::set_absorbers(const AbsorberView& absorbers) {
  materialize();                                // a pending set was emitted into the old domain
  grid_.build(absorbers, settings_.cell_size);  // validates the view (normals included)
  down_rays_ = 0;
  slot_normal_.clear();
  if (!absorbers.normals.empty()) {
    slot_normal_.resize(grid_.sphere_count());
    for (std::size_t slot = 0; slot < slot_normal_.size(); ++slot)
      slot_normal_[slot] = normalized(absorbers.normals[static_cast<std::size_t>(grid_.id_of(slot))]);
  }
  if (!domain_given_) {
    double rmax = 0.0;
    for (double r : absorbers.radii) rmax = std::max(rmax, r);
    const double m = settings_.domain_margin > 0.0 ? settings_.domain_margin : 2.0 * rmax;
    domain_ = grid_.bounds();
    if (!domain_.empty()) {
      domain_.lo -= Vec3{m, m, m};
      domain_.hi += Vec3{m, m, m};
    }
  }
  domain_holds_grid_ = box_holds(domain_, grid_.bounds());
}

void RayTracer::recount_in_flight() {
  // A blocked compensated sum over the live rays (fixed blocks, combined in order): the same
  // for any thread count; O(live rays), nothing in instantaneous mode.
  const std::size_t n = rays_.size();
  const std::size_t nsb = (n + sum_block - 1) / sum_block;
  ledger_partial_.assign(nsb, CompensatedSum{});
  const long nsbl = static_cast<long>(nsb);
  const Ray* rays = rays_.data();
#pragma omp parallel for schedule(static) if (nsb > 4)
  for (long bl = 0; bl < nsbl; ++bl) {
    const std::size_t b = static_cast<std::size_t>(bl);
    CompensatedSum part;
    for (std::size_t i = b * sum_block, e = std::min(n, i + sum_block); i < e; ++i) part.add(rays[i].energy);
    ledger_partial_[b] = part;
  }
  in_flight_ = CompensatedSum{};
  for (std::size_t b = 0; b < nsb; ++b) in_flight_.add(ledger_partial_[b]);
}

void RayTracer::serialize(BinaryWriter& w) const {
  materialize();
  static_assert(std::is_trivially_copyable_v<Ray>);
  w.put<std::uint64_t>(rays_.size());
  for (const Ray& r : rays_) w.put(r);
  for (const CompensatedSum* c : {&emitted_, &absorbed_, &escaped_, &cut_off_, &in_flight_}) {
    w.put(c->sum);
    w.put(c->comp);
  }
  w.put(ledger_.rays_emitted);
  w.put(ledger_.hits);
  w.put(ledger_.rays_escaped);
  w.put(ledger_.rays_cut_off);
  w.put(next_set_);
  w.put<std::uint8_t>(started_ ? 1 : 0);
}

void RayTracer::restore(BinaryReader& r) {
  const auto n = r.get<std::uint64_t>();
  if (n > (std::uint64_t{1} << 40)) throw Error("checkpoint: implausible number of rays in flight");
  rays_.clear();
  pending_.count = 0;
  for (std::uint64_t k = 0; k < n; ++k) rays_.push_back(r.get<Ray>());
  for (CompensatedSum* c : {&emitted_, &absorbed_, &escaped_, &cut_off_, &in_flight_}) {
    c->sum = r.get<double>();
    c->comp = r.get<double>();
  }
  ledger_.rays_emitted = r.get<std::uint64_t>();
  ledger_.hits = r.get<std::uint64_t>();
  ledger_.rays_escaped = r.get<std::uint64_t>();
  ledger_.rays_cut_off = r.get<std::uint64_t>();
  next_set_ = r.get<std::uint64_t>();
  started_ = r.get<std::uint8_t>() != 0;
  publish_ledger();
}

void RayTracer::publish_ledger() {
  ledger_.in_flight = in_flight_.value();
  ledger_.emitted = emitted_.value();
  ledger_.absorbed = absorbed_.value();
  ledger_.escaped = escaped_.value();
  ledger_.cut_off = cut_off_.value();
}

void RayTracer::advance(const Beam& beam, double t, double dt, std::span<double> energy_out) {
  require(dt > 0.0 && std::isfinite(dt) && std::isfinite(t), "ray tracer: time step must be > 0");
  require(energy_out.size() == grid_.sphere_count(),
          "ray tracer: output span size differs from absorber count");
  std::fill(energy_out.begin(), energy_out.end(), 0.0);
  const double dtr = settings_.set_interval;
  if (!started_) {
    next_set_ = static_cast<std::uint64_t>(std::max(0.0, std::ceil(t / dtr)));
    while (next_set_ > 0 && static_cast<double>(next_set_ - 1) * dtr >= t) --next_set_;
    started_ = true;
  }
  const double t_end = t + dt;
  const bool instantaneous = settings_.speed_reduction == 0.0;
  const double speed = instantaneous ? inf : constants::speed_of_light / settings_.speed_reduction;  // eq. 11
  if (!instantaneous && live_rays() > 0) propagate_from(speed * dt, 0, energy_out);
  for (;;) {
    const double tk = static_cast<double>(next_set_) * dtr;
    if (!(tk < t_end)) break;
    const std::size_t begin = live_rays();
    const double e = beam.energy(tk, tk + dtr);
    if (e > 0.0) emit_set(beam.state(tk), e, next_set_);
    ++next_set_;
    if (!instantaneous && live_rays() > begin) propagate_from(speed * (t_end - tk), begin, energy_out);
  }
  if (instantaneous && live_rays() > 0) propagate_from(inf, 0, energy_out);
  publish_ledger();
}

}  // namespace slmsim::laser
