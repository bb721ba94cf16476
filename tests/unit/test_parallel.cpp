// core/parallel.hpp on one process (the MPI paths are tested under mpirun by cli.test_mpi): the slab
// partition is balanced, cut along the longest axis, and consistent with its restriction.
#include <gtest/gtest.h>

#include <vector>

#include "slmsim/core/parallel.hpp"

using slmsim::parallel::Partition;

namespace {
std::vector<double> lattice(int nx, int ny, int nz) {
  std::vector<double> xyz;
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) xyz.insert(xyz.end(), {0.1 * j, 1.0 * i, 0.2 * k});  // y is longest
  return xyz;
}
}  // namespace

TEST(Parallel, OneProcessIsRankZeroOfOne) {
  EXPECT_EQ(slmsim::parallel::rank(), 0);
  EXPECT_EQ(slmsim::parallel::size(), 1);
  EXPECT_TRUE(slmsim::parallel::writes_files());
  EXPECT_EQ(slmsim::parallel::broadcast(std::int64_t{42}), 42);
  EXPECT_TRUE(slmsim::parallel::any(true));
}

TEST(Parallel, SlabsAreBalancedAndCutAlongTheLongestAxis) {
  const auto xyz = lattice(10, 3, 4);  // 120 points, the long axis is the coordinate 1.0 * i
  for (int ranks : {1, 2, 3, 7}) {
    const Partition p = Partition::slabs(xyz, ranks);
    ASSERT_EQ(p.size(), 120u);
    std::vector<int> count(static_cast<std::size_t>(ranks), 0);
    for (std::size_t i = 0; i < p.size(); ++i) ++count[static_cast<std::size_t>(p.owner(i))];
    for (int c : count) {
      EXPECT_GE(c, 120 / ranks);
      EXPECT_LE(c, 120 / ranks + 1);
    }
    // Slabs: the owner never decreases along the long axis.
    for (std::size_t a = 0; a < p.size(); ++a)
      for (std::size_t b = 0; b < p.size(); ++b) {
        if (xyz[3 * a + 1] < xyz[3 * b + 1]) {
          EXPECT_LE(p.owner(a), p.owner(b));
        }
      }
  }
  const Partition one = Partition::slabs(xyz, 1);
  EXPECT_EQ(one.owned().size(), 120u);
  std::vector<double> v(120, 1.5);
  one.gather(v.data());  // one rank: nothing to gather, nothing changed
  EXPECT_EQ(v, std::vector<double>(120, 1.5));
}

TEST(Parallel, RestrictionKeepsTheOwners) {
  const auto xyz = lattice(8, 2, 2);
  const Partition p = Partition::slabs(xyz, 4);
  const std::vector<std::size_t> sub{0, 5, 7, 9, 31};
  const Partition r = p.restricted(sub);
  ASSERT_EQ(r.size(), sub.size());
  for (std::size_t k = 0; k < sub.size(); ++k) EXPECT_EQ(r.owner(k), p.owner(sub[k]));
  EXPECT_EQ(r.ranks(), 4);
}
