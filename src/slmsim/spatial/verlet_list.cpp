#include "slmsim/spatial/verlet_list.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "slmsim/core/error.hpp"

namespace slmsim::spatial {

void VerletList::build(const std::vector<Vec3>& x, const std::vector<double>& r, std::size_t free_count,
                       double skin) {
  const std::size_t n = x.size();
  require(skin >= 0.0, "neighbour list: skin must not be negative");
  skin_ = skin;
  ++builds_;
  reference_ = x;
  first_.clear();
  second_.clear();
  incident_offset_.assign(n + 1, 0);
  incident_.clear();
  if (n == 0) return;

  Vec3 lo{std::numeric_limits<double>::max(), std::numeric_limits<double>::max(),
          std::numeric_limits<double>::max()};
  Vec3 hi = -lo;
  double rmax = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    require(is_finite(x[i]), "neighbour list: a particle position is not finite");
    lo = {std::min(lo.x, x[i].x), std::min(lo.y, x[i].y), std::min(lo.z, x[i].z)};
    hi = {std::max(hi.x, x[i].x), std::max(hi.y, x[i].y), std::max(hi.z, x[i].z)};
    rmax = std::max(rmax, r[i]);
  }
  double cell = 2.0 * rmax + skin;
  // Cap the number of cells (a far-flying particle must not allocate a huge grid).
  const auto dims_for = [&](double h) {
    return std::array<long long, 3>{static_cast<long long>((hi.x - lo.x) / h) + 1,
                                    static_cast<long long>((hi.y - lo.y) / h) + 1,
                                    static_cast<long long>((hi.z - lo.z) / h) + 1};
  };
  auto dims = dims_for(cell);
  while (dims[0] * dims[1] * dims[2] > 8 * static_cast<long long>(n) + 64) {
    cell *= 1.5;
    dims = dims_for(cell);
  }
  const long long nx = dims[0], ny = dims[1], nz = dims[2];
  const std::size_t ncells = static_cast<std::size_t>(nx * ny * nz);
  const double inv_cell = 1.0 / cell;
  std::vector<std::int32_t> cell_of(n);
  cell_start_.assign(ncells + 1, 0);
  for (std::size_t i = 0; i < n; ++i) {
    const long long cx = std::min(nx - 1, static_cast<long long>((x[i].x - lo.x) * inv_cell));
    const long long cy = std::min(ny - 1, static_cast<long long>((x[i].y - lo.y) * inv_cell));
    const long long cz = std::min(nz - 1, static_cast<long long>((x[i].z - lo.z) * inv_cell));
    cell_of[i] = static_cast<std::int32_t>((cz * ny + cy) * nx + cx);
    ++cell_start_[cell_of[i] + 1];
  }
  for (std::size_t c = 0; c < ncells; ++c) cell_start_[c + 1] += cell_start_[c];
  cell_items_.assign(n, 0);
  {
    std::vector<std::int32_t> fill(cell_start_.begin(), cell_start_.end() - 1);
    for (std::size_t i = 0; i < n; ++i) cell_items_[fill[cell_of[i]]++] = static_cast<std::int32_t>(i);
  }

  // Two passes (count, then fill) over particles, each independent: parallel and deterministic.
  pair_offset_.assign(n + 1, 0);
  const auto visit = [&](std::size_t i, auto&& emit) {
    const long long c = cell_of[i];
    const long long cx = c % nx, cy = (c / nx) % ny, cz = c / (nx * ny);
    const double ri = r[i];
    const Vec3 xi = x[i];
    const bool i_static = i >= free_count;
    for (long long dz = -1; dz <= 1; ++dz) {
      const long long z = cz + dz;
      if (z < 0 || z >= nz) continue;
      for (long long dy = -1; dy <= 1; ++dy) {
        const long long y = cy + dy;
        if (y < 0 || y >= ny) continue;
        for (long long dx = -1; dx <= 1; ++dx) {
          const long long xx = cx + dx;
          if (xx < 0 || xx >= nx) continue;
          const std::size_t cc = static_cast<std::size_t>((z * ny + y) * nx + xx);
          for (std::int32_t k = cell_start_[cc]; k < cell_start_[cc + 1]; ++k) {
            const std::size_t j = static_cast<std::size_t>(cell_items_[k]);
            if (j <= i) continue;
            if (i_static && j >= free_count) continue;
            const double cut = ri + r[j] + skin;
            if (norm2(xi - x[j]) < cut * cut) emit(j);
          }
        }
      }
    }
  };
#pragma omp parallel for schedule(static) if (n > 1024)
  for (std::size_t i = 0; i < n; ++i) {
    std::int32_t count = 0;
    visit(i, [&](std::size_t) { ++count; });
    pair_offset_[i + 1] = count;
  }
  for (std::size_t i = 0; i < n; ++i) pair_offset_[i + 1] += pair_offset_[i];
  const std::size_t pairs = static_cast<std::size_t>(pair_offset_[n]);
  first_.resize(pairs);
  second_.resize(pairs);
#pragma omp parallel for schedule(static) if (n > 1024)
  for (std::size_t i = 0; i < n; ++i) {
    std::int32_t k = pair_offset_[i];
    std::vector<std::int32_t> local;
    visit(i, [&](std::size_t j) { local.push_back(static_cast<std::int32_t>(j)); });
    std::sort(local.begin(), local.end());  // order independent of the cell layout
    for (std::int32_t j : local) {
      first_[static_cast<std::size_t>(k)] = static_cast<std::int32_t>(i);
      second_[static_cast<std::size_t>(k)] = j;
      ++k;
    }
  }
  // Incident table, filled in increasing pair order.
  for (std::size_t p = 0; p < pairs; ++p) {
    ++incident_offset_[static_cast<std::size_t>(first_[p]) + 1];
    ++incident_offset_[static_cast<std::size_t>(second_[p]) + 1];
  }
  for (std::size_t i = 0; i < n; ++i) incident_offset_[i + 1] += incident_offset_[i];
  incident_.assign(2 * pairs, 0);
  std::vector<std::int32_t> fill(incident_offset_.begin(), incident_offset_.end() - 1);
  for (std::size_t p = 0; p < pairs; ++p) {
    const auto pi = static_cast<std::int32_t>(p);
    incident_[static_cast<std::size_t>(fill[static_cast<std::size_t>(first_[p])]++)] = pi << 1;
    incident_[static_cast<std::size_t>(fill[static_cast<std::size_t>(second_[p])]++)] = (pi << 1) | 1;
  }
}

bool VerletList::needs_rebuild(const std::vector<Vec3>& x) const {
  if (builds_ == 0 || x.size() != reference_.size()) return true;
  const double limit2 = 0.25 * skin_ * skin_;
  const std::size_t n = x.size();
  int moved = 0;
#pragma omp parallel for schedule(static) reduction(| : moved) if (n > 1024)
  for (std::size_t i = 0; i < n; ++i)
    if (norm2(x[i] - reference_[i]) > limit2) moved = 1;
  return moved != 0;
}

}  // namespace slmsim::spatial
