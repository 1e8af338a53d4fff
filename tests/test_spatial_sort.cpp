// Particles::sort_spatially: a permutation (every grain's data moves
// together), and it brings neighbours close in memory: the index distance
// of near pairs drops from ~N/2 for a random order to about one x-y slab of
// bins.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <numeric>
#include <vector>

#include "test_support.hpp"

namespace granheat {
namespace {

// The q-quantile of |i - j| over pairs closer than r (brute force in a periodic cube).
double index_distance(const Particles& p, const LeesEdwardsCell& cell, Real r, double q) {
  std::vector<double> gaps;
  for (const auto& [i, j] : test::brute_pairs(p, cell, r)) gaps.push_back(static_cast<double>(j - i));
  EXPECT_GT(gaps.size(), p.size());
  const auto k = static_cast<std::size_t>(q * static_cast<double>(gaps.size()));
  std::nth_element(gaps.begin(), gaps.begin() + static_cast<std::ptrdiff_t>(k), gaps.end());
  return gaps[k];
}

TEST(SpatialSort, IsAPermutationThatBringsNeighboursClose) {
  const Vec3 L(24.0, 24.0, 24.0);
  Particles p = test::random_grains(8000, L, 1.0, 0.2, 11);
  for (std::size_t i = 0; i < p.size(); ++i) p.velocity[i] = Vec3(static_cast<Real>(i), 0.0, 0.0);  // a tag
  const LeesEdwardsCell cell(L, 0.0);
  const double before = index_distance(p, cell, 1.5, 0.75);
  std::map<double, std::pair<Vec3, Real>> by_tag;
  for (std::size_t i = 0; i < p.size(); ++i) by_tag[p.velocity[i].x()] = {p.position[i], p.diameter[i]};

  p.sort_spatially(L, 1.2);
  const double after = index_distance(p, cell, 1.5, 0.75);
  std::vector<double> tags;
  for (std::size_t i = 0; i < p.size(); ++i) {
    tags.push_back(p.velocity[i].x());
    const auto& [x, d] = by_tag.at(p.velocity[i].x());  // the same grain's position and size
    EXPECT_EQ(p.position[i], x);
    EXPECT_EQ(p.diameter[i], d);
    EXPECT_EQ(p.id[i], static_cast<Index>(i));
  }
  std::sort(tags.begin(), tags.end());
  EXPECT_EQ(std::adjacent_find(tags.begin(), tags.end()), tags.end());  // no grain twice
  // Third quartile of the index distance of near pairs: random order ~N/2
  // (4031 measured); 20^3 bins in lexicographic order put the next z layer
  // 400 bins (~400 grains) away (402 measured). (A Morton order gives 98
  // here but was slower in the 1e5-grain benchmark: its jumps across octant
  // boundaries cost more than the slab distance.)
  EXPECT_GT(before, 2500.0);
  EXPECT_LT(after, 600.0) << "before " << before;
}

// The order is a stable sort by cell, x fastest in a cube (cells of the
// bin's width, counted here by brute force): the grains of one cell keep
// their index order. Computed into reused scratch, it equals the order
// returned by the allocating form.
TEST(SpatialSort, OrderIsAStableSortByCell) {
  const Vec3 L(12.0, 12.0, 12.0);
  const Particles p = test::random_grains(3000, L, 1.0, 0.2, 3);
  const Real bin = 2.0;  // 6 x 6 x 6 cells, ~14 grains each
  std::vector<long> cell(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Vec3& x = p.position[i];
    const auto c = [&](int a) { return static_cast<long>(x[a] / bin); };
    cell[i] = (c(2) * 6 + c(1)) * 6 + c(0);
  }
  std::vector<std::size_t> expected(p.size());
  std::iota(expected.begin(), expected.end(), std::size_t{0});
  std::stable_sort(expected.begin(), expected.end(), [&](std::size_t a, std::size_t b) { return cell[a] < cell[b]; });
  EXPECT_EQ(p.spatial_order(L, bin), expected);
  PermutationScratch scratch;
  scratch.order.assign(7, 0);  // stale contents are overwritten
  for (int pass = 0; pass < 2; ++pass) {
    p.spatial_order(L, bin, scratch);
    EXPECT_EQ(scratch.order, expected) << "pass " << pass;
  }
}

// In an elongated box the long axis is the slowest of the order, so that a
// layer (the memory distance to the next layer's neighbours) is a section
// across the short axes: 13 x 13 cells of width 1.2 here, not 40 x 13.
TEST(SpatialSort, TheLongAxisIsTheSlowest) {
  const Vec3 L(48.0, 16.0, 16.0);
  Particles p = test::random_grains(8000, L, 1.0, 0.2, 5);
  const LeesEdwardsCell cell(L, 0.0);
  p.sort_spatially(L, 1.2);
  const double q75 = index_distance(p, cell, 1.5, 0.75);
  // ~1 grain per cell: ~13 x 13 cells per layer (x-fastest order: ~520).
  EXPECT_LT(q75, 300.0);
  EXPECT_GT(q75, 100.0);
  // Consecutive grains are neighbours along y (the fastest axis): |dx| stays within a cell.
  std::size_t same_x_cell = 0;
  for (std::size_t i = 1; i < p.size(); ++i)
    same_x_cell += static_cast<int>(p.position[i].x() / 1.2) == static_cast<int>(p.position[i - 1].x() / 1.2) ? 1 : 0;
  EXPECT_GT(same_x_cell, p.size() * 9 / 10);
}

}  // namespace
}  // namespace granheat
