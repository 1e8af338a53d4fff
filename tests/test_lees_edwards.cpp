// LeesEdwardsCell (PHYSICS.md 2): nearest image against a brute force over
// image shifts, wrapping (positions inside, image of the original, velocity
// jump), the shear offset, and the relative velocity across the boundary.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "granheat/cell/lees_edwards_cell.hpp"
#include "granheat/integrate/velocity_verlet.hpp"
#include "test_support.hpp"

namespace granheat {
namespace {

// The image rounding equals std::nearbyint (halves to even) below 2^51, also
// next to halves, stays within 1 beyond, and passes NaN and infinities
// through (an earlier version converted them to an integer, which is
// undefined: the sanitizer gate caught it).
TEST(LeesEdwardsCell, NearestIntegerIsNearbyint) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<Real> u(-50.0, 50.0);
  std::vector<Real> values = {0.0,
                              -0.0,
                              0.5,
                              -0.5,
                              1.5,
                              -1.5,
                              2.5,
                              0.49999999999999994,
                              -0.49999999999999994,
                              std::nextafter(0.5, 1.0),
                              1e15 + 0.5,
                              0x1p50 + 0.5,
                              -0x1p50 - 1.5};
  for (int k = 0; k < 10000; ++k) values.push_back(u(rng));
  for (Real v : values) EXPECT_EQ(LeesEdwardsCell::nearest_integer(v), std::nearbyint(v)) << v;
  EXPECT_TRUE(std::isnan(LeesEdwardsCell::nearest_integer(std::numeric_limits<Real>::quiet_NaN())));
  EXPECT_EQ(LeesEdwardsCell::nearest_integer(std::numeric_limits<Real>::infinity()),
            std::numeric_limits<Real>::infinity());
  for (Real big : {0x1p51, 0x1p53 + 2.0, 1e300, -1e300})  // beyond 2^51: within 1
    EXPECT_LE(std::abs(LeesEdwardsCell::nearest_integer(big) - big), 1.0) << big;
}

std::vector<Vec3> test_cells() { return {Vec3(4, 4, 4), Vec3(6.5, 3.2, 5), Vec3(3, 7.3, 4.1), Vec3(10, 2.5, 2.5)}; }

std::vector<Real> test_offsets(Real lx) {
  return {0.0,
          1e-300,
          1e-12,
          1e-9,
          lx / 3.0,
          0.5 * lx,
          lx - 1e-9,
          lx * (1 - 1e-16),
          0.77 * lx,
          1.0,
          std::nextafter(lx, 0.0)};
}

// The integer image (kx, ky, kz) with b = x_j + shift(k) - x_i, if any.
bool is_image(const LeesEdwardsCell& cell, const Vec3& xi, const Vec3& xj, const Vec3& b, int ky) {
  const Vec3& L = cell.lengths();
  const Vec3 d = b - (xj - xi);
  if (std::abs(d.y() - ky * L.y()) > 1e-12 * L.y()) return false;
  const Real kx = std::round((d.x() - ky * cell.shear_offset()) / L.x());
  const Real kz = std::round(d.z() / L.z());
  return (d - test::image_shift(cell, static_cast<int>(kx), ky, static_cast<int>(kz))).norm() < 1e-12 * L.norm();
}

TEST(LeesEdwardsCell, NearestImageMatchesBruteForce) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<Real> u(0.0, 1.0);
  long checked_near = 0, crossing = 0;
  for (const Vec3& L : test_cells())
    for (const Real s : test_offsets(L.x())) {
      LeesEdwardsCell cell(L, 0.3);
      cell.set_shear_offset(s);
      ASSERT_GE(cell.shear_offset(), 0.0);
      ASSERT_LT(cell.shear_offset(), L.x());
      const Real half = 0.5 * L.minCoeff();
      for (int t = 0; t < 3000; ++t) {
        Vec3 xi(u(rng) * L.x(), u(rng) * L.y(), u(rng) * L.z());
        Vec3 xj(u(rng) * L.x(), u(rng) * L.y(), u(rng) * L.z());
        if (t % 10 == 0) {  // straddling the y boundary, near the faces
          xi.y() = L.y() * (1 - 1e-3 * u(rng));
          xj.y() = (t % 20 == 0) ? 0.0 : 1e-3 * L.y() * u(rng);
        }
        const PairImage img = cell.nearest_image(xi, xj);
        const test::BruteImage brute = test::brute_nearest_image(cell, xi, xj);
        ASSERT_TRUE(is_image(cell, xi, xj, img.branch, img.image_y)) << "s=" << s << " L=" << L.transpose();
        if (brute.branch.norm() < half * (1 - 1e-9)) {
          // Unique nearest image below half the smallest cell length.
          ASSERT_LT((img.branch - brute.branch).norm(), 1e-12 * L.norm())
              << "s=" << s << " L=" << L.transpose() << " xi=" << xi.transpose() << " xj=" << xj.transpose();
          ASSERT_EQ(img.image_y, brute.ky);
          ++checked_near;
          if (img.image_y != 0) ++crossing;
        } else {
          ASSERT_GE(img.branch.norm(), brute.branch.norm() * (1 - 1e-12));
        }
      }
    }
  EXPECT_GT(checked_near, 20000);
  EXPECT_GT(crossing, 2000);
}

TEST(LeesEdwardsCell, ShearOffsetAdvancesWithHeightAndWraps) {
  LeesEdwardsCell cell(Vec3(5.0, 3.0, 4.0), 0.7);
  Real total = 0;
  for (int k = 0; k < 1000; ++k) {
    const Real dt = 0.01 * (1 + k % 3);
    if (k % 100 == 0) cell.set_height(3.0 + 0.01 * (k / 100));  // ds/dt = gamma_dot Ly(t)
    total += 0.7 * cell.lengths().y() * dt;
    cell.advance_shear(dt);
    ASSERT_GE(cell.shear_offset(), 0.0);
    ASSERT_LT(cell.shear_offset(), 5.0);
  }
  EXPECT_NEAR(cell.shear_offset(), std::fmod(total, 5.0), 1e-11);
  cell.set_shear_offset(5.0);
  EXPECT_EQ(cell.shear_offset(), 0.0);
  cell.set_shear_offset(-1e-18);
  EXPECT_GE(cell.shear_offset(), 0.0);
  EXPECT_LT(cell.shear_offset(), 5.0);
  cell.set_shear_offset(-1.5);
  EXPECT_NEAR(cell.shear_offset(), 3.5, 1e-15);
}

TEST(LeesEdwardsCell, WrapKeepsInsideAndMapsToAnImage) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<Real> u(0.0, 1.0);
  long crossings = 0;
  for (const Vec3& L : test_cells())
    for (const Real s : test_offsets(L.x())) {
      const Real rate = 0.4;
      LeesEdwardsCell cell(L, rate);
      cell.set_shear_offset(s);
      std::vector<Vec3> xs;
      for (int t = 0; t < 500; ++t)
        xs.emplace_back((2 * u(rng) - 0.5) * L.x(), (2 * u(rng) - 0.5) * L.y(), (2 * u(rng) - 0.5) * L.z());
      // Edge cases: just below zero (the sum rounds up to L), on the faces.
      for (const Real y :
           {-1e-18, -1e-300, -0.0, 0.0, L.y(), std::nextafter(L.y(), 0.0), -L.y(), 2 * L.y(),
            std::nextafter(2 * L.y(), 0.0), std::nextafter(-L.y(), 0.0), -std::numeric_limits<Real>::denorm_min()})
        for (const Real x : {-1e-18, 0.0, L.x(), 0.3 * L.x(), std::nextafter(2 * L.x(), 0.0)})
          xs.emplace_back(x, y, -1e-18);
      for (const Vec3& x0 : xs) {
        const Vec3 v0(0.1, -0.2, 0.3);
        Vec3 x = x0, v = v0;
        cell.wrap(x, v);
        for (int a = 0; a < 3; ++a) {
          ASSERT_GE(x[a], 0.0) << "axis " << a << " from " << x0.transpose();
          ASSERT_LT(x[a], L[a]) << "axis " << a << " from " << x0.transpose();
        }
        // The original is an image of the wrapped grain: x0 = x + shift(k),
        // moving with v + ky gamma_dot Ly.
        const Vec3 d = x0 - x;
        const int ky = static_cast<int>(std::round(d.y() / L.y()));
        const int kx = static_cast<int>(std::round((d.x() - ky * cell.shear_offset()) / L.x()));
        const int kz = static_cast<int>(std::round(d.z() / L.z()));
        ASSERT_LT((d - test::image_shift(cell, kx, ky, kz)).norm(), 1e-12 * L.norm())
            << "s=" << s << " from " << x0.transpose() << " to " << x.transpose();
        ASSERT_NEAR(v0.x() - v.x(), ky * rate * L.y(), 1e-12) << "from " << x0.transpose();
        ASSERT_EQ(v.y(), v0.y());
        ASSERT_EQ(v.z(), v0.z());
        if (ky != 0) ++crossings;
        // Wrapping is idempotent.
        Vec3 x2 = x, v2 = v;
        cell.wrap(x2, v2);
        ASSERT_EQ(x2, x);
        ASSERT_EQ(v2, v);
      }
    }
  EXPECT_GT(crossings, 5000);
}

TEST(LeesEdwardsCell, RelativeVelocityOfMeanFlowIsAffine) {
  // Grains at rest in the mean flow, v = gamma_dot (y - Ly/2) e_x, with the
  // cell height breathing: the pair relative velocity (v_j - v_i + offset)
  // is the affine one, gamma_dot r_y e_x + (dLy/dt / Ly) r_y e_y, for pairs
  // across the y boundary too.
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<Real> u(0.0, 1.0);
  const Vec3 L(5.0, 4.0, 3.0);
  for (const Real s : {0.0, 1.3, 4.9999}) {
    LeesEdwardsCell cell(L, 0.25);
    cell.set_shear_offset(s);
    cell.set_height_rate(-0.03);
    int across = 0;
    for (int t = 0; t < 2000; ++t) {
      const Vec3 xi(u(rng) * L.x(), u(rng) * L.y(), u(rng) * L.z());
      const Vec3 xj(u(rng) * L.x(), u(rng) * L.y(), u(rng) * L.z());
      const Vec3 vi(cell.streaming_velocity(xi.y()), 0, 0), vj(cell.streaming_velocity(xj.y()), 0, 0);
      const PairImage img = cell.nearest_image(xi, xj);
      const Vec3 rel = vj - vi + cell.relative_velocity_offset(img);
      const Vec3 affine(0.25 * img.branch.y(), -0.03 / L.y() * img.branch.y(), 0.0);
      ASSERT_LT((rel - affine).norm(), 1e-14) << "image " << img.image_y;
      across += img.image_y != 0;
    }
    EXPECT_GT(across, 300);  // about a quarter of random pairs
  }
  // The streaming profile has zero mean over the height.
  LeesEdwardsCell cell(L, 0.25);
  EXPECT_DOUBLE_EQ(cell.streaming_velocity(0.0) + cell.streaming_velocity(L.y()), 0.0);
}

TEST(LeesEdwardsCell, RelativeVelocityIsTimeDerivativeOfBranch) {
  // Grains drifting with arbitrary velocities (drift wraps them, the offset
  // advances as ds/dt = gamma_dot Ly): the branch of every close pair changes
  // by (v_j - v_i + offset) dt, exactly for straight-line motion, also when a
  // grain crosses the y boundary during the step.
  std::mt19937_64 rng(13);
  std::uniform_real_distribution<Real> u(0.0, 1.0);
  const Vec3 L(6.0, 5.0, 4.0);
  LeesEdwardsCell cell(L, 0.6);
  cell.set_shear_offset(5.7);
  Particles p = test::random_grains(400, L, 1.0, 0.0, 21);
  for (auto& v : p.velocity) v = Vec3(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5);
  const Real dt = 0.05;
  int crossed = 0;
  for (int step = 0; step < 20; ++step) {
    std::vector<std::pair<std::pair<Index, Index>, std::pair<Vec3, Vec3>>> before;
    for (std::size_t i = 0; i < p.size(); ++i)
      for (std::size_t j = i + 1; j < p.size(); ++j) {
        const PairImage img = cell.nearest_image(p.position[i], p.position[j]);
        if (img.branch.norm() < 1.0)
          before.push_back({{static_cast<Index>(i), static_cast<Index>(j)},
                            {img.branch, p.velocity[j] - p.velocity[i] + cell.relative_velocity_offset(img)}});
      }
    const std::vector<Vec3> y_before = p.position;
    cell.advance_shear(dt);
    drift(p, cell, dt);
    for (std::size_t i = 0; i < p.size(); ++i) crossed += std::abs(p.position[i].y() - y_before[i].y()) > 0.5 * L.y();
    for (const auto& [pair, bv] : before) {
      const Vec3 now = cell.nearest_image(p.position[pair.first], p.position[pair.second]).branch;
      ASSERT_LT((now - bv.first - bv.second * dt).norm(), 1e-12) << pair.first << "," << pair.second;
    }
  }
  EXPECT_GT(crossed, 5);
}

TEST(LeesEdwardsCell, DilationVelocityMatchesAffineBranchChange) {
  // dilate() scales positions (and the offset) affinely; the offset term
  // diag(dL/dt / L) r_c of relative_velocity_offset is the rate of change of
  // the branch of grains at rest.
  const Vec3 L(5.0, 4.0, 6.0);
  Particles p = test::random_grains(300, L, 1.0, 0.0, 4);
  LeesEdwardsCell cell(L, 0.0);
  cell.set_shear_offset(1.7);
  const Vec3 rate(0.0, -0.02, 0.0);
  cell.set_length_rate(rate);
  const Real dt = 1e-4;
  std::vector<std::pair<Index, Index>> pairs = test::brute_pairs(p, cell, 1.5);
  std::vector<Vec3> expect;
  for (const auto& [i, j] : pairs) {
    const PairImage img = cell.nearest_image(p.position[i], p.position[j]);
    expect.push_back(img.branch + dt * cell.relative_velocity_offset(img));
  }
  dilate(p, cell, L + dt * rate);
  EXPECT_NEAR(cell.shear_offset(), 1.7, 1e-15);
  for (std::size_t c = 0; c < pairs.size(); ++c) {
    const Vec3 now = cell.nearest_image(p.position[pairs[c].first], p.position[pairs[c].second]).branch;
    ASSERT_LT((now - expect[c]).norm(), 1e-12);
  }
  EXPECT_GT(pairs.size(), 100u);
}

}  // namespace
}  // namespace granheat
