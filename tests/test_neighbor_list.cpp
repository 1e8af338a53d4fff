// NeighborList: the half list with skin against an O(N^2) brute force over
// nearest images, for polydisperse sets, cell shapes down to the smallest
// allowed one and shear offsets at and near the awkward values; the too-small
// cell; and the rebuild criterion (peculiar moves, affine shear, dilation).
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <random>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "granheat/core/error.hpp"
#include "granheat/integrate/velocity_verlet.hpp"
#include "granheat/neighbor/neighbor_list.hpp"
#include "test_support.hpp"

namespace granheat {
namespace {

using test::includes_all;
using test::list_pairs;

constexpr Real kSkin = 0.3;

// Random grains at roughly 0.6 grains per unit volume (many pairs within the
// list radius), diameters uniform in [0.8, 1.2].
Particles grains_for(const Vec3& L, std::uint64_t seed) {
  const auto n = static_cast<std::size_t>(std::max(8.0, 0.6 * L.prod()));
  return test::random_grains(n, L, 1.0, 0.2, seed);
}

void expect_sorted_half_list(const NeighborList& list) {
  for (std::size_t c = 0; c < list.size(); ++c) {
    ASSERT_LT(list.first()[c], list.second()[c]);
    if (c > 0) {
      ASSERT_TRUE(std::pair(list.first()[c - 1], list.second()[c - 1]) < std::pair(list.first()[c], list.second()[c]))
          << "not sorted or duplicated at " << c;
    }
  }
}

TEST(NeighborList, BuildMatchesBruteForce) {
  long pairs = 0, cases = 0;
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<Real> u(0.0, 1.0);
  std::uint64_t seed = 1;
  for (int shape = 0; shape < 7; ++shape) {
    // The radius is only known from the grains: draw them in a guessed cell,
    // then rescale positions and cell to the actual radius.
    const Real r0 = 1.2 + kSkin;  // upper bound of cutoff + skin
    const std::vector<Vec3> shapes = {
        Vec3(2, 2, 2),       // smallest allowed cell: 2 x 2 x 2 linked cells
        Vec3(2, 2.01, 2.3),  // just above it
        Vec3(3.1, 2, 5),    Vec3(2, 6.2, 2.5), Vec3(7.3, 3.05, 2.2), Vec3(4.5, 4.5, 4.5), Vec3(10.1, 2.2, 3.3),
    };
    const Vec3 L_guess = shapes[shape] * r0;
    Particles p = grains_for(L_guess, seed++);
    const Real r = p.max_diameter() + kSkin;
    // Rescale so that the smallest cell is exactly twice the list radius.
    const Vec3 L = shapes[shape] * r;
    for (auto& x : p.position) x = x.cwiseProduct(L.cwiseQuotient(L_guess));
    const Real w = L.x() / std::floor(L.x() / r);  // linked-cell width along x
    std::vector<Real> offsets = {0.0,       1e-9,      L.x() / 3, L.x() - 1e-9, 0.5 * L.x(),
                                 w,         w - 1e-12, w + 1e-12, 2 * w,        std::nextafter(L.x(), 0.0),
                                 L.x() - r, r,         L.x() - w};
    for (int k = 0; k < 6; ++k) offsets.push_back(u(rng) * L.x());
    for (const Real s : offsets) {
      LeesEdwardsCell cell(L, 0.1);
      cell.set_shear_offset(s);
      const auto expect = test::brute_pairs_within_reach(p, cell, kSkin);
      for (int threads : {1, 2, 3}) {  // built on threads: the same list
        NeighborList list(p.max_diameter(), kSkin);
        list.build(p, cell, threads);
        expect_sorted_half_list(list);
        ASSERT_EQ(list_pairs(list), expect) << "L=" << L.transpose() << " s=" << s << " threads " << threads;
      }
      pairs += static_cast<long>(expect.size());
      ++cases;
    }
  }
  EXPECT_GT(pairs, 20 * cases);
}

TEST(NeighborList, TooSmallCellThrows) {
  Particles p = test::random_grains(10, Vec3::Constant(4.0), 1.0, 0.0, 2);
  const Real r = 1.0 + kSkin;
  for (int a = 0; a < 3; ++a) {
    Vec3 L = Vec3::Constant(4.0);
    L[a] = std::nextafter(2 * r, 0.0);
    NeighborList list(1.0, kSkin);
    EXPECT_THROW(list.build(p, LeesEdwardsCell(L, 0.0)), Error) << "axis " << a;
    L[a] = 2 * r;
    EXPECT_NO_THROW(list.build(p, LeesEdwardsCell(L, 0.0))) << "axis " << a;
  }
}

TEST(NeighborList, PeculiarMovesBelowHalfSkinNeedNoRebuild) {
  std::mt19937_64 rng(23);
  std::normal_distribution<Real> g;
  std::uniform_real_distribution<Real> u(0.0, 1.0);
  const Vec3 L(7.0, 6.0, 5.0);
  for (const Real s : {0.0, 2.2, 6.9999}) {
    Particles p = grains_for(L, 31);
    LeesEdwardsCell cell(L, 0.2);
    cell.set_shear_offset(s);
    NeighborList list(p.max_diameter(), kSkin);
    list.build(p, cell);
    list.set_reference_shear(12.5);
    EXPECT_FALSE(list.needs_rebuild(p, cell, 12.5));
    // Every grain moves by just under skin / 2 in a random direction (and is
    // wrapped): no pair can have closed in by the skin.
    for (std::size_t i = 0; i < p.size(); ++i) {
      p.position[i] += 0.4999 * kSkin * Vec3(g(rng), g(rng), g(rng)).normalized();
      cell.wrap(p.position[i], p.velocity[i]);
    }
    EXPECT_FALSE(list.needs_rebuild(p, cell, 12.5)) << "s=" << s;
    EXPECT_TRUE(includes_all(list_pairs(list), test::brute_pairs_within_reach(p, cell, 0.0))) << "s=" << s;
    // One grain further than skin / 2 from its build position: rebuild.
    Vec3 x = p.position[5];
    p.position[5] += 0.52 * kSkin * Vec3(0.0, 1.0, 0.0);
    cell.wrap(p.position[5], p.velocity[5]);
    EXPECT_TRUE(list.needs_rebuild(p, cell, 12.5)) << "s=" << s;
    p.position[5] = x;
    // A grain with a different count (list out of date) forces a rebuild.
    Particles more = p;
    test::add_grain(more, Vec3::Constant(1.0), 1.0);
    EXPECT_TRUE(list.needs_rebuild(more, cell, 12.5));
  }
}

// Moves the grains with the mean shear flow gamma_dot (y - Ly/2) e_x for a
// shear displacement ds (offset advanced by ds), as a run does.
void shear_affinely(Particles& p, LeesEdwardsCell& cell, Real ds) {
  const Real ly = cell.lengths().y();
  cell.set_shear_offset(cell.shear_offset() + ds);
  for (std::size_t i = 0; i < p.size(); ++i) {
    p.position[i].x() += ds * (p.position[i].y() / ly - 0.5);
    cell.wrap(p.position[i], p.velocity[i]);
  }
}

TEST(NeighborList, AffineShearWithinAllowanceNeedsNoRebuild) {
  // Under the affine flow a pair's separation changes by d_gamma r_y with
  // |r_y| < cutoff + skin, d_gamma = ds / Ly. While d_gamma (cutoff + skin)
  // stays below the skin the list stays valid, whatever the cell height.
  const Vec3 L(6.0, 9.0, 4.0);
  for (const Real s0 : {0.0, 3.1, 5.9999}) {
    Particles p = grains_for(L, 41);
    LeesEdwardsCell cell(L, 0.2);
    cell.set_shear_offset(s0);
    NeighborList list(p.max_diameter(), kSkin);
    list.build(p, cell);
    list.set_reference_shear(-4.0);
    const Real allowed = kSkin / list.radius() * L.y();  // ds at which d_gamma r = skin
    shear_affinely(p, cell, 0.95 * allowed);
    EXPECT_FALSE(list.needs_rebuild(p, cell, -4.0 + 0.95 * allowed)) << "s0=" << s0;
    EXPECT_TRUE(includes_all(list_pairs(list), test::brute_pairs_within_reach(p, cell, 0.0))) << "s0=" << s0;
    // Beyond the allowance the list asks for a rebuild (also when the grains
    // did not follow the flow: the offset change alone).
    shear_affinely(p, cell, 0.1 * allowed);
    EXPECT_TRUE(list.needs_rebuild(p, cell, -4.0 + 1.05 * allowed)) << "s0=" << s0;
    Particles q = grains_for(L, 41);
    EXPECT_TRUE(list.needs_rebuild(q, cell, -4.0 + 1.05 * allowed)) << "s0=" << s0;
    EXPECT_TRUE(list.needs_rebuild(q, cell, -4.0 - 1.05 * allowed)) << "s0=" << s0;
  }
}

TEST(NeighborList, ListStaysCompleteInShearedBreathingCell) {
  // A run-like sequence: shear offset advancing, the height breathing
  // (affine dilation), grains jiggling and crossing the y boundary; rebuild
  // only when needs_rebuild says so. At every step the list must hold every
  // touching pair.
  std::mt19937_64 rng(47);
  std::normal_distribution<Real> g;
  const Vec3 L0(6.0, 7.0, 4.5);
  Particles p = grains_for(L0, 53);
  LeesEdwardsCell cell(L0, 0.5);
  cell.set_shear_offset(1.0);
  NeighborList list(p.max_diameter(), kSkin);
  Real total_shear = 0;
  list.build(p, cell);
  list.set_reference_shear(total_shear);
  long rebuilds = 0;
  const int steps = 300;
  for (int step = 0; step < steps; ++step) {
    const Real ds = 0.5 * cell.lengths().y() * 0.01;  // gamma_dot Ly dt
    total_shear += ds;
    shear_affinely(p, cell, ds);
    for (std::size_t i = 0; i < p.size(); ++i) {
      p.position[i] += 0.004 * Vec3(g(rng), g(rng), g(rng));
      cell.wrap(p.position[i], p.velocity[i]);
    }
    Vec3 L = cell.lengths();
    L.y() *= 1.0 + 0.002 * std::sin(0.1 * step);
    dilate(p, cell, L);
    if (list.needs_rebuild(p, cell, total_shear)) {
      list.build(p, cell);
      list.set_reference_shear(total_shear);
      ++rebuilds;
    }
    ASSERT_TRUE(includes_all(list_pairs(list), test::brute_pairs_within_reach(p, cell, 0.0))) << "step " << step;
  }
  EXPECT_GT(rebuilds, 2);
  // The skin does its job: the affine shear uses up the skin in about
  // skin / (d_gamma radius) = 0.3 / (0.005 * 1.5) = 40 steps, the jiggle
  // (max over the grains of a 3D random walk of 0.004 per axis per step) in
  // about 20 together with it, so about 15 rebuilds. Measuring the affine
  // shear from y = 0 instead of mid-height would add d_gamma Ly = 0.035 per
  // step and give about 50.
  EXPECT_LT(rebuilds, 30);
}

TEST(NeighborList, FusedFirstHalfStepIsKickDilateDriftAndTheRebuildCheck) {
  // kick_dilate_drift (one pass, block by block) against half_kick, dilate
  // and drift in turn, and its largest displacement against needs_rebuild:
  // grains fast enough that many cross every face in a step (and the y face
  // with the Lees-Edwards shift), with and without a dilation, on 1 and 2
  // threads and across several grain blocks.
  std::mt19937_64 rng(71);
  std::normal_distribution<Real> g;
  const Vec3 L0(9.0, 12.0, 8.0);
  Particles start = grains_for(L0, 67);  // 518 grains: three blocks, the last one short
  ASSERT_GT(start.size(), 2 * detail::kGrainBlock);
  for (std::size_t i = 0; i < start.size(); ++i) {
    start.velocity[i] = Vec3(g(rng), g(rng), g(rng));
    start.angular_velocity[i] = Vec3(g(rng), g(rng), g(rng));
    start.force[i] = Vec3(g(rng), g(rng), g(rng));
    start.torque[i] = Vec3(g(rng), g(rng), g(rng));
  }
  const Real dt = 0.4;
  for (int threads : {1, 2}) {
    for (bool dilating : {false, true}) {
      Particles fused = start, separate = start;
      LeesEdwardsCell fused_cell(L0, 0.3), separate_cell(L0, 0.3);
      fused_cell.set_shear_offset(1.3);
      separate_cell.set_shear_offset(1.3);
      NeighborList list(start.max_diameter(), kSkin);
      list.build(start, fused_cell);
      Real total_shear = 0.0;
      list.set_reference_shear(total_shear);
      long crossings = 0, rebuilds_due = 0;
      for (int step = 0; step < 4; ++step) {
        Vec3 L = fused_cell.lengths();
        if (dilating) L.y() *= 1.0 + 0.01 * (step % 2 == 0 ? 1.0 : -0.7);
        total_shear += fused_cell.shear_rate() * L.y() * dt;
        fused.force = separate.force;  // what a contact pass would have accumulated
        fused.torque = separate.torque;
        const std::vector<Vec3> before = separate.position;
        half_kick(separate, dt);
        dilate(separate, separate_cell, L);
        separate_cell.advance_shear(dt);
        drift(separate, separate_cell, dt);
        const bool expected = list.needs_rebuild(separate, separate_cell, total_shear);

        const Dilation dilation = dilate_cell(fused_cell, L);
        EXPECT_EQ(dilation.active, dilating);
        fused_cell.advance_shear(dt);
        const Real max2 = kick_dilate_drift(fused, dilation, fused_cell, dt, threads,
                                            list.displacement_since_build(fused_cell, total_shear));
        for (std::size_t i = 0; i < start.size(); ++i) {
          for (int a = 0; a < 3; ++a) {
            ASSERT_EQ(fused.position[i][a], separate.position[i][a]) << "grain " << i << " step " << step;
            ASSERT_EQ(fused.velocity[i][a], separate.velocity[i][a]) << "grain " << i << " step " << step;
            ASSERT_EQ(fused.angular_velocity[i][a], separate.angular_velocity[i][a]) << "grain " << i;
            ASSERT_EQ(fused.force[i][a], 0.0) << "grain " << i;  // used, and zeroed for the next pass
            ASSERT_EQ(fused.torque[i][a], 0.0) << "grain " << i;
          }
          crossings += std::abs(separate.position[i].y() - before[i].y()) > 0.5 * L.y() ? 1 : 0;
        }
        Real brute = 0.0;
        const DisplacementSinceBuild d = list.displacement_since_build(separate_cell, total_shear);
        for (std::size_t i = 0; i < start.size(); ++i)
          brute = std::max(brute, d.squared(i, separate.position[i].data()));
        EXPECT_EQ(max2, brute);
        EXPECT_EQ(list.exceeds_skin(max2, fused_cell, total_shear), expected);
        rebuilds_due += expected ? 1 : 0;
        // Without a list the check cannot pass: kick_dilate_drift with NoDisplacement returns 0.
        Particles copy = fused;
        EXPECT_EQ(kick_dilate_drift(copy, Dilation{}, fused_cell, 0.0, threads, NoDisplacement{}), 0.0);
      }
      EXPECT_GT(crossings, 10);
      EXPECT_GT(rebuilds_due, 0);  // the grains moved much more than the skin
    }
  }
  // The check itself: a list that has not moved does not need a rebuild.
  LeesEdwardsCell cell(L0, 0.3);
  NeighborList list(start.max_diameter(), kSkin);
  list.build(start, cell);
  list.set_reference_shear(0.0);
  EXPECT_FALSE(list.exceeds_skin(0.0, cell, 0.0));
  EXPECT_TRUE(list.exceeds_skin(kSkin * kSkin, cell, 0.0));  // 2 |d'| > skin
  EXPECT_FALSE(list.exceeds_skin(0.2 * kSkin * kSkin, cell, 0.0));
}

// ------------------------------------------------------------ contact history
//
// A sliding, rolling, twisting pair with prescribed straight-line motion
// (drift only, no kicks) and a spectator grain that enters and leaves the
// neighbour list (so the pair's slot in the table moves). The reference run
// is in a large static cell, far from any boundary, with a fixed table. The
// test run is the same motion translated into a sheared Lees-Edwards cell so
// that both grains cross the y boundary (wrapped with the advancing offset),
// with the list rebuilt from scratch every step. The history (tangential
// spring, rolling and twist angles) must survive: same forces and torques
// to round-off.
namespace {

struct KinematicRun {
  Particles p;
  LeesEdwardsCell cell;
  ContactTable table;
  NeighborList list;
  ContactModel model = contact_model_from({.friction = 2.0, .rolling_limit = 0.5}, 0.1);
  bool rebuild = false;
  void step(Real dt) {
    cell.advance_shear(dt);  // offset first, then drift + wrap (as Simulation::step)
    drift(p, cell, dt);
    if (rebuild) {
      list.build(p, cell);
      table.assign_pairs(list.first(), list.second());
    }
    compute_contact_forces(p, cell, table, model, dt);
  }
};

// Grain 0: spectator passing grain 1 at 1.15 (inside the list radius 1.3,
// outside contact); grains 1 (i) and 2 (j): in contact, j above i.
Particles history_grains(const Vec3& origin) {
  Particles p;
  test::add_grain(p, origin + Vec3(1.15, 0.0, -3.0), 1.0);
  test::add_grain(p, origin, 1.0);
  test::add_grain(p, origin + Vec3(0.0, 0.98, 0.0), 1.0);
  p.velocity[0] = Vec3(0.01, 0.1, 0.6);
  p.velocity[1] = Vec3(0.01, 0.1, 0.0);
  p.velocity[2] = p.velocity[1] + Vec3(0.015, 0.0, 0.005);  // sliding
  p.angular_velocity[1] = Vec3(0.0, 0.0, 0.01);             // rolling
  p.angular_velocity[2] = Vec3(0.003, 0.02, 0.0);           // twisting + rolling
  return p;
}

}  // namespace

// assign_pairs merges in place (forward for pairs that move to a lower or
// the same slot, backward for those that move up): against a map from pair
// to history, for new lists that grow, shrink, shift both ways at once, keep
// nothing or everything, and for the table's own arrays as the new list.
TEST(ContactTable, AssignPairsKeepsTheHistoryOfSurvivingPairs) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<Real> u(-1.0, 1.0);
  using Pair = std::pair<Index, Index>;
  auto random_pairs = [&](int grains, double keep) {
    std::vector<Pair> v;
    std::bernoulli_distribution take(keep);
    for (Index i = 0; i < grains; ++i)
      for (Index j = i + 1; j < grains; ++j)
        if (take(rng)) v.emplace_back(i, j);
    return v;
  };
  auto set_pairs = [](ContactTable& t, const std::vector<Pair>& v) {
    std::vector<Index> f, s;
    for (const auto& [i, j] : v) {
      f.push_back(i);
      s.push_back(j);
    }
    t.assign_pairs(f, s);
  };
  long survived = 0, trials = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const int grains = 2 + trial % 40;
    ContactTable table;
    set_pairs(table, random_pairs(grains, 0.05 + 0.9 * (trial % 7) / 6.0));
    std::map<Pair, std::tuple<Vec3, Vec3, Real, Real>> history;
    for (std::size_t c = 0; c < table.size(); ++c) {
      table.tangential_displacement[c] = Vec3(u(rng), u(rng), u(rng));
      table.rolling_angle[c] = Vec3(u(rng), u(rng), u(rng));
      table.twist_angle[c] = u(rng);
      table.contact_radius[c] = 1.0 + u(rng);
      history[{table.first[c], table.second[c]}] = {table.tangential_displacement[c], table.rolling_angle[c],
                                                    table.twist_angle[c], table.contact_radius[c]};
    }
    const std::vector<Pair> next = random_pairs(grains, 0.05 + 0.9 * (trial % 5) / 4.0);
    if (trial % 11 == 0) {  // the table's own arrays as the new list: nothing changes
      table.assign_pairs(table.first, table.second);
    } else {
      set_pairs(table, next);
      ASSERT_EQ(table.size(), next.size());
    }
    for (std::size_t c = 0; c < table.size(); ++c) {
      const Pair key{table.first[c], table.second[c]};
      if (trial % 11 != 0) {
        ASSERT_EQ(key, next[c]);
      }
      const auto it = history.find(key);
      if (it == history.end()) {
        EXPECT_EQ(table.tangential_displacement[c], Vec3::Zero());
        EXPECT_EQ(table.rolling_angle[c], Vec3::Zero());
        EXPECT_EQ(table.twist_angle[c], 0.0);
        EXPECT_EQ(table.contact_radius[c], 0.0);
        continue;
      }
      ++survived;
      const auto& [t, r, tw, a] = it->second;
      ASSERT_EQ(table.tangential_displacement[c], t) << "trial " << trial << " slot " << c;
      ASSERT_EQ(table.rolling_angle[c], r);
      ASSERT_EQ(table.twist_angle[c], tw);
      ASSERT_EQ(table.contact_radius[c], a);
    }
    ++trials;
  }
  EXPECT_GT(survived, 20 * trials);
}

TEST(ContactHistory, SurvivesRebuildsAndLeesEdwardsWrap) {
  const Real dt = 0.01;
  const int steps = 1000;
  KinematicRun ref;
  ref.cell = LeesEdwardsCell(Vec3::Constant(30.0), 0.0);
  ref.p = history_grains(Vec3::Constant(15.0));
  ref.table = test::table_of({{1, 2}});

  KinematicRun run;
  const Vec3 L(6.0, 5.0, 7.0);
  const Real rate = 0.3;
  run.cell = LeesEdwardsCell(L, rate);
  run.cell.set_shear_offset(1.234);
  // i just below the top face crosses at t = 9.85, j at t = 0.05.
  run.p = history_grains(Vec3(2.0, L.y() - 0.985, 3.5));
  for (std::size_t g = 0; g < run.p.size(); ++g) run.cell.wrap(run.p.position[g], run.p.velocity[g]);
  run.list = NeighborList(1.0, kSkin);
  run.rebuild = true;
  run.list.build(run.p, run.cell);
  run.table.assign_pairs(run.list.first(), run.list.second());

  // Control: the same test run, but its history is lost once at mid-run.
  KinematicRun amnesia = run;

  int wraps = 0, spectator_listed = 0;
  Real max_ft = 0, amnesia_diff = 0, scale = 0;
  for (int s = 0; s < steps; ++s) {
    const Vec3 y_before(run.p.position[0].y(), run.p.position[1].y(), run.p.position[2].y());
    ref.step(dt);
    run.step(dt);
    if (s == steps / 2) amnesia.table = ContactTable{};
    amnesia.step(dt);
    for (int g = 1; g <= 2; ++g) wraps += std::abs(run.p.position[g].y() - y_before[g]) > 0.5 * L.y();
    spectator_listed += run.list.size() > 1;
    ASSERT_GT(ref.p.force[2].norm(), 0.0) << "contact lost at step " << s;
    scale = std::max(scale, ref.p.force[2].norm());  // peak force so far
    for (int g = 1; g <= 2; ++g) {
      const Real df = (run.p.force[g] - ref.p.force[g]).norm() / scale;
      const Real dtq = (run.p.torque[g] - ref.p.torque[g]).norm() / scale;
      // Round-off only: the two runs differ by a translation, so each drift
      // step rounds differently (systematically, ~1e-15 per step on
      // positions of 15), about 1e-12 on the overlap of 0.02 after 1000 steps.
      ASSERT_LT(df, 1e-9) << "grain " << g << " step " << s;
      ASSERT_LT(dtq, 1e-9) << "grain " << g << " step " << s;
    }
    amnesia_diff = std::max(amnesia_diff, (amnesia.p.force[2] - ref.p.force[2]).norm() / scale);
    const Vec3 n = Vec3::UnitY();
    max_ft = std::max(max_ft, (ref.p.force[2] - ref.p.force[2].dot(n) * n).norm());
  }
  EXPECT_EQ(wraps, 2);  // both grains crossed the y boundary
  EXPECT_GT(spectator_listed, 10);
  EXPECT_LT(spectator_listed, steps);
  EXPECT_GT(max_ft, 0.1 * ref.p.force[2].norm());  // a real tangential spring
  // The control shows the comparison is sensitive to the history.
  EXPECT_GT(amnesia_diff, 0.05);
}

TEST(ContactHistory, RebuildEveryStepIsBitwiseNeutral) {
  // The same run with the list rebuilt every step or never (the pairs stay
  // within the list radius): identical to the last bit.
  const Vec3 L(6.0, 5.0, 7.0);
  auto make = [&](bool rebuild) {
    KinematicRun r;
    r.cell = LeesEdwardsCell(L, 0.3);
    r.cell.set_shear_offset(4.4);
    r.p = history_grains(Vec3(2.0, L.y() - 0.5, 3.5));
    for (std::size_t g = 0; g < r.p.size(); ++g) r.cell.wrap(r.p.position[g], r.p.velocity[g]);
    r.list = NeighborList(1.0, 1.0);  // large skin: the first list holds all pairs met
    r.list.build(r.p, r.cell);
    r.table.assign_pairs(r.list.first(), r.list.second());
    r.rebuild = rebuild;
    return r;
  };
  KinematicRun a = make(false), b = make(true);
  for (int s = 0; s < 600; ++s) {
    a.step(0.01);
    b.step(0.01);
    for (int g = 1; g <= 2; ++g) {
      ASSERT_EQ(a.p.force[g], b.p.force[g]) << s;
      ASSERT_EQ(a.p.torque[g], b.p.torque[g]) << s;
    }
  }
  EXPECT_GT(a.p.force[2].norm(), 0.0);
}

}  // namespace
}  // namespace granheat
