#include "slmsim/laser/ray_tracer.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>

#include <fmt/format.h>

#include "slmsim/core/constants.hpp"
#include "slmsim/core/error.hpp"
#include "slmsim/core/rng.hpp"

namespace slmsim::laser {

namespace {

constexpr double inf = std::numeric_limits<double>::infinity();
constexpr std::size_t block_size = 256;  // rays per work block (fixed: keeps results thread-count independent)

}  // namespace

// Neumaier's compensated summation step.
void RayTracer::CompensatedSum::add(double x) {
  const double t = sum + x;
  if (std::fabs(sum) >= std::fabs(x)) comp += (sum - t) + x;
  else comp += (x - t) + sum;
  sum = t;
}

RayTracer::RayTracer(RayTracerSettings s) : settings_(std::move(s)) {
  require(settings_.set_interval > 0.0 && std::isfinite(settings_.set_interval), "ray-set interval must be > 0 s");
  require(settings_.rays_per_set < (std::size_t{1} << 32), "rays per set must be < 2^32");
  require(settings_.speed_reduction >= 0.0 && std::isfinite(settings_.speed_reduction),
          "ray speed reduction k_reduce must be >= 0 (0 = instantaneous)");
  require(settings_.speed_reduction == 0.0 || settings_.speed_reduction >= 1.0,
          "ray speed reduction k_reduce must be >= 1 (rays cannot be faster than light) or 0 (instantaneous)");
  require(settings_.min_energy_fraction >= 0.0 && settings_.min_energy_fraction < 1.0,
          "minimum ray energy fraction must lie in [0, 1)");
  require(settings_.max_hits_per_ray >= 1, "max hits per ray must be >= 1");
  require(settings_.domain_margin >= 0.0, "domain margin must be >= 0");
  validate(settings_.reflectance);
  domain_given_ = !settings_.domain.empty();
  domain_ = settings_.domain;
}

void RayTracer::set_absorbers(const AbsorberView& absorbers) {
  grid_.build(absorbers, settings_.cell_size);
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
}

void RayTracer::emit_set(const BeamState& state, double set_energy, std::uint64_t set_index) {
  const std::size_t n = settings_.rays_per_set;
  if (n == 0 || !(set_energy > 0.0)) return;
  require(std::isfinite(set_energy), "ray set energy must be finite");
  require(state.radius > 0.0, "beam radius must be > 0");
  require(!domain_.empty(), "ray tracer: no domain (set absorbers or give a domain box)");
  const Vec3 d = normalized(state.direction);
  Vec3 e1, e2;
  orthonormal_basis(d, e1, e2);
  const double R = state.radius, R2 = R * R;
  const bool gaussian = state.profile == BeamProfile::gaussian;
  const bool weighted = gaussian && settings_.energy_mode == RayEnergyMode::uniform_positions_weighted;
  const bool sampled = gaussian && !weighted;
  const double one_minus_e2 = -std::expm1(-2.0);
  const bool record = record_set_ >= 0 && static_cast<std::uint64_t>(record_set_) == set_index;
  if (record) paths_.clear();

  // 1. Start points in the beam plane (u, v) and weights, ray i from its own random stream.
  emit_u_.resize(n);
  emit_v_.resize(n);
  emit_w_.resize(n);
  const long nl = static_cast<long>(n);
  const std::uint64_t seed = settings_.seed;
#pragma omp parallel for schedule(static) if (n > 4096)
  for (long il = 0; il < nl; ++il) {
    const std::size_t i = static_cast<std::size_t>(il);
    RandomStream rs(seed, RngPurpose::ray_position, (set_index << 32) + i);
    double u, v, w = 1.0;
    if (sampled) {
      // Inverse CDF of the truncated Gaussian e^{-2ρ²/R²}, ρ ≤ R.
      const double rho = std::sqrt(-0.5 * R2 * std::log1p(-rs.uniform() * one_minus_e2));
      const double phi = 2.0 * constants::pi * rs.uniform();
      u = rho * std::cos(phi);
      v = rho * std::sin(phi);
    } else {
      do {  // uniform in the disc by rejection from the square (π/4 acceptance)
        u = R * (2.0 * rs.uniform() - 1.0);
        v = R * (2.0 * rs.uniform() - 1.0);
      } while (u * u + v * v > R2);
      if (weighted) w = std::exp(-2.0 * (u * u + v * v) / R2);
    }
    emit_u_[i] = u;
    emit_v_[i] = v;
    emit_w_[i] = w;
  }
  // 2. Energies (serial, in index order): E_i = E_k w_i / Σw; the last ray takes the remainder
  //    E_k − Σ_{i<n} E_i (compensated), so the exact sum of the set is E_k to one rounding.
  double wsum = 0.0;
  for (std::size_t i = 0; i < n; ++i) wsum += emit_w_[i];
  CompensatedSum partial;
  for (std::size_t i = 0; i < n; ++i) {
    emit_w_[i] = (i + 1 < n) ? set_energy * (emit_w_[i] / wsum) : std::max(0.0, set_energy - partial.value());
    partial.add(emit_w_[i]);
  }
  // 3. Coherent order: counting sort by a 2D bin (about one grid cell) of the start point, rows
  //    in serpentine order. Neighbouring rays then walk the same cells (cache and branch
  //    friendly); the order depends only on the set, never on the thread count.
  double h = grid_.cell_count() > 0 ? grid_.cell_size() : R / 8.0;
  std::size_t nb1 = static_cast<std::size_t>(std::ceil(2.0 * R / h));
  while (nb1 * nb1 > 4 * n + 16) {
    h *= 1.5;
    nb1 = static_cast<std::size_t>(std::ceil(2.0 * R / h));
  }
  nb1 = std::max<std::size_t>(nb1, 1);
  emit_bin_.assign(nb1 * nb1 + 1, 0);
  emit_key_.resize(n);
  const double inv_h = 1.0 / h;
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t bx = std::min(nb1 - 1, static_cast<std::size_t>(std::max(0.0, (emit_u_[i] + R) * inv_h)));
    const std::size_t by = std::min(nb1 - 1, static_cast<std::size_t>(std::max(0.0, (emit_v_[i] + R) * inv_h)));
    const std::size_t key = by * nb1 + ((by & 1) ? nb1 - 1 - bx : bx);
    emit_key_[i] = static_cast<std::uint32_t>(key);
    ++emit_bin_[key + 1];
  }
  for (std::size_t b = 0; b + 1 < emit_bin_.size(); ++b) emit_bin_[b + 1] += emit_bin_[b];
  const std::size_t first = rays_.size();
  rays_.resize(first + n);
  emit_slot_.resize(n);
  for (std::size_t i = 0; i < n; ++i) emit_slot_[i] = static_cast<std::uint32_t>(emit_bin_[emit_key_[i]]++);
  // 4. Rays, moved back along the axis to where the beam enters the domain. A ray that never
  //    enters keeps its start point; propagate() books it as escaped.
  const Box domain = domain_;
  const Vec3 focal = state.focal_point;
  const double min_fraction = settings_.min_energy_fraction;
  Ray* out = rays_.data() + first;
#pragma omp parallel for schedule(static) if (n > 4096)
  for (long il = 0; il < nl; ++il) {
    const std::size_t i = static_cast<std::size_t>(il);
    Ray& ray = out[emit_slot_[i]];
    ray.position = focal + e1 * emit_u_[i] + e2 * emit_v_[i];
    ray.direction = d;
    ray.energy = emit_w_[i];
    ray.min_energy = min_fraction * ray.energy;
    ray.last_hit = -1;
    ray.path = -1;
    double s0, s1;
    if (clip_to_box(domain, ray.position, d, s0, s1) && s1 >= 0.0) ray.position = ray.position + d * s0;
  }
  for (std::size_t k = 0; k < n; ++k) {
    Ray& ray = out[k];
    emitted_.add(ray.energy);
    if (record) {
      ray.path = static_cast<std::int64_t>(paths_.size());
      paths_.push_back({ray.position});
    }
  }
  ledger_.rays_emitted += n;
  publish_ledger();
}

template <class Reflectance>
void RayTracer::propagate_impl(const Reflectance& reflectance, double distance, std::size_t begin,
                               std::span<double> energy_out) {
  const std::size_t nr = rays_.size();
  if (begin >= nr) return;
  const std::size_t count = nr - begin;
  const std::size_t nb = (count + block_size - 1) / block_size;
  if (blocks_.size() < nb) blocks_.resize(nb);
  const bool first_only = settings_.absorb_first_hit_only;
  const std::size_t max_hits = settings_.max_hits_per_ray;
  const Box domain = domain_;
  const SphereGrid& grid = grid_;
  Ray* rays = rays_.data();
  std::vector<std::vector<Vec3>>& paths = paths_;

#pragma omp parallel for schedule(dynamic, 1) if (nb > 1)
  for (std::size_t b = 0; b < nb; ++b) {
    Block& blk = blocks_[b];
    const std::size_t r0 = begin + b * block_size, r1 = std::min(nr, r0 + block_size);
    blk.hits.clear();
    blk.hit_end.resize(r1 - r0);
    blk.escaped.resize(r1 - r0);
    blk.cut_off.resize(r1 - r0);
    blk.alive.resize(r1 - r0);
    for (std::size_t r = r0; r < r1; ++r) {
      Ray& ray = rays[r];
      const std::size_t k = r - r0;
      double escaped = 0.0, cut = 0.0;
      bool alive = true;
      double remaining = distance;
      std::size_t nhits = 0;
      Vec3 p = ray.position, d = ray.direction;
      double e = ray.energy;
      std::int64_t last = ray.last_hit;
      for (;;) {
        double te0, te1;
        const Vec3 inv_d{1.0 / d.x, 1.0 / d.y, 1.0 / d.z};
        if (!is_finite(p) || !clip_to_box_inv(domain, p, inv_d, te0, te1) || te1 < 0.0) {
          escaped = e;
          alive = false;
          break;
        }
        const double t_dom = te1;
        double t;
        Vec3 centre;
        const std::int64_t id = grid.first_hit(p, d, inv_d, std::min(remaining, t_dom), last, t, centre);
        if (id < 0) {
          if (t_dom <= remaining) {
            p = p + d * t_dom;
            escaped = e;
            alive = false;
          } else {
            p = p + d * remaining;
          }
          break;
        }
        p = p + d * t;
        remaining -= t;
        const std::size_t a = static_cast<std::size_t>(id);
        const Vec3 pc = p - centre;
        const Vec3 n = pc * (1.0 / std::sqrt(norm2(pc)));  // eq. 45 (normalised: |p − c| = r only to rounding)
        const double cos_i = -dot(d, n);                         // eq. 48
        const double R = reflectance(cos_i);
        const double e_reflected = R * e;
        blk.hits.push_back({static_cast<std::uint32_t>(a), e - e_reflected});  // eq. 37
        e = e_reflected;
        d = reflect(d, n);  // eq. 44–47 (|n| = 1 to rounding, so |d| stays 1 to rounding)
        last = id;
        if (ray.path >= 0) paths[static_cast<std::size_t>(ray.path)].push_back(p);
        ++nhits;
        if (first_only || e < ray.min_energy || nhits >= max_hits || e == 0.0) {
          cut = e;
          alive = false;
          break;
        }
      }
      if (ray.path >= 0) {
        auto& poly = paths[static_cast<std::size_t>(ray.path)];
        if (is_finite(p) && !(poly.back() == p)) poly.push_back(p);
      }
      ray.position = p;
      ray.direction = d;
      ray.energy = alive ? e : 0.0;
      ray.last_hit = last;
      blk.hit_end[k] = static_cast<std::uint32_t>(blk.hits.size());
      blk.escaped[k] = escaped;
      blk.cut_off[k] = cut;
      blk.alive[k] = alive ? 1 : 0;
    }
  }

  // Serial merge in ray order: deposits and ledger are independent of the thread count.
  next_rays_.clear();
  next_rays_.insert(next_rays_.end(), rays_.begin(), rays_.begin() + static_cast<std::ptrdiff_t>(begin));
  for (std::size_t b = 0; b < nb; ++b) {
    const Block& blk = blocks_[b];
    const std::size_t r0 = begin + b * block_size, r1 = std::min(nr, r0 + block_size);
    std::uint32_t h = 0;
    for (std::size_t r = r0; r < r1; ++r) {
      const std::size_t k = r - r0;
      for (; h < blk.hit_end[k]; ++h) {
        energy_out[blk.hits[h].absorber] += blk.hits[h].energy;
        absorbed_.add(blk.hits[h].energy);
      }
      ledger_.hits += blk.hit_end[k] - (k == 0 ? 0u : blk.hit_end[k - 1]);
      if (blk.alive[k]) {
        next_rays_.push_back(rays_[r]);
      } else {
        if (blk.escaped[k] > 0.0) {
          escaped_.add(blk.escaped[k]);
          ++ledger_.rays_escaped;
        }
        if (blk.cut_off[k] > 0.0) {
          cut_off_.add(blk.cut_off[k]);
          ++ledger_.rays_cut_off;
        }
      }
    }
  }
  rays_.swap(next_rays_);
}

void RayTracer::propagate(double distance, std::span<double> energy_out) { propagate_from(distance, 0, energy_out); }

void RayTracer::propagate_from(double distance, std::size_t begin, std::span<double> energy_out) {
  require(energy_out.size() == grid_.sphere_count(), "ray tracer: output span size differs from absorber count");
  require(distance >= 0.0, "ray propagation distance must be >= 0");
  std::visit([&](const auto& model) { propagate_impl(model, distance, begin, energy_out); }, settings_.reflectance);
  publish_ledger();
}

void RayTracer::publish_ledger() {
  CompensatedSum flight;
  for (const Ray& r : rays_) flight.add(r.energy);
  ledger_.in_flight = flight.value();
  ledger_.emitted = emitted_.value();
  ledger_.absorbed = absorbed_.value();
  ledger_.escaped = escaped_.value();
  ledger_.cut_off = cut_off_.value();
}

void RayTracer::advance(const Beam& beam, double t, double dt, std::span<double> energy_out) {
  require(dt > 0.0 && std::isfinite(dt) && std::isfinite(t), "ray tracer: time step must be > 0");
  require(energy_out.size() == grid_.sphere_count(), "ray tracer: output span size differs from absorber count");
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
  if (!instantaneous && !rays_.empty()) propagate_from(speed * dt, 0, energy_out);
  for (;;) {
    const double tk = static_cast<double>(next_set_) * dtr;
    if (!(tk < t_end)) break;
    const std::size_t begin = rays_.size();
    const double e = beam.energy(tk, tk + dtr);
    if (e > 0.0) emit_set(beam.state(tk), e, next_set_);
    ++next_set_;
    if (!instantaneous && rays_.size() > begin) propagate_from(speed * (t_end - tk), begin, energy_out);
  }
  if (instantaneous && !rays_.empty()) propagate_from(inf, 0, energy_out);
  publish_ledger();
}

void write_ray_paths_vtp(const std::string& path, const std::vector<std::vector<Vec3>>& polylines) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp);
    if (!out) throw Error(fmt::format("{}: cannot open for writing", tmp));
    std::size_t npoints = 0;
    for (const auto& l : polylines) npoints += l.size();
    out << "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
        << "  <PolyData>\n"
        << fmt::format("    <Piece NumberOfPoints=\"{}\" NumberOfVerts=\"0\" NumberOfLines=\"{}\" NumberOfStrips=\"0\" "
                       "NumberOfPolys=\"0\">\n",
                       npoints, polylines.size())
        << "      <Points>\n        <DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n";
    for (const auto& l : polylines)
      for (const Vec3& p : l) out << fmt::format("          {:.17g} {:.17g} {:.17g}\n", p.x, p.y, p.z);
    out << "        </DataArray>\n      </Points>\n      <Lines>\n"
        << "        <DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n";
    std::size_t k = 0;
    for (const auto& l : polylines) {
      out << "         ";
      for (std::size_t i = 0; i < l.size(); ++i) out << ' ' << k++;
      out << '\n';
    }
    out << "        </DataArray>\n        <DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n";
    k = 0;
    for (const auto& l : polylines) {
      k += l.size();
      out << "          " << k << '\n';
    }
    out << "        </DataArray>\n      </Lines>\n      <CellData Scalars=\"ray\">\n"
        << "        <DataArray type=\"Int64\" Name=\"ray\" format=\"ascii\">\n";
    for (std::size_t i = 0; i < polylines.size(); ++i) out << "          " << i << '\n';
    out << "        </DataArray>\n      </CellData>\n    </Piece>\n  </PolyData>\n</VTKFile>\n";
    out.flush();
    if (!out) throw Error(fmt::format("{}: write failed", tmp));
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) throw Error(fmt::format("{}: cannot rename to {}: {}", tmp, path, ec.message()));
}

}  // namespace slmsim::laser
