// Re-sorting the grains in memory during a run (numerics.sort_every,
// Simulation::sort_grains): the contact history follows each pair when its
// grains are renumbered, a sorted run is the unsorted one up to the order of
// floating-point sums (grain by grain, through the ids), and snapshots are
// written in id order whatever the memory order.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <numeric>
#include <random>
#include <string>
#include <vector>

#include "granheat/io/hdf5_file.hpp"
#include "granheat/io/output_writer.hpp"
#include "granheat/measure/contact_sums.hpp"
#include "granheat/measure/measurement.hpp"
#include "granheat/scenario/model_from_config.hpp"
#include "test_support.hpp"
#include "thermal_support.hpp"

namespace granheat {
namespace {

using thermal_test::sheared_packing;

// The in-place permute (cycle following, with reused flags) against a copy
// of every item from its order: the identity, random permutations of every
// length up to 40, a type with a non-trivial move.
TEST(Permute, InPlaceEqualsTheCopyOfEachItemFromItsOrder) {
  std::mt19937 rng(11);
  std::vector<char> moved;
  for (std::size_t n = 0; n <= 40; ++n) {
    for (int trial = 0; trial < 4; ++trial) {
      std::vector<std::size_t> order(n);
      std::iota(order.begin(), order.end(), std::size_t{0});
      if (trial > 0) std::shuffle(order.begin(), order.end(), rng);
      std::vector<double> values(n);
      std::vector<std::string> names(n);
      for (std::size_t k = 0; k < n; ++k) {
        values[k] = 0.5 * static_cast<double>(k) + 1.0;
        names[k] = "grain " + std::to_string(k);
      }
      std::vector<double> expected_values;
      std::vector<std::string> expected_names;
      for (std::size_t k : order) {
        expected_values.push_back(values[k]);
        expected_names.push_back(names[k]);
      }
      permute(values, order, moved);
      permute(names, order, moved);
      EXPECT_EQ(values, expected_values) << n << " items, trial " << trial;
      EXPECT_EQ(names, expected_names) << n << " items, trial " << trial;
    }
  }
}

TEST(ContactTable, RenumberKeepsEachPairsHistorySeenFromItsFirstGrain) {
  ContactTable t = test::table_of({{0, 1}, {0, 2}, {1, 2}});
  for (std::size_t c = 0; c < 3; ++c) {
    const auto k = static_cast<Real>(c + 1);
    t.tangential_displacement[c] = Vec3(k, 2 * k, 3 * k);
    t.rolling_angle[c] = Vec3(-k, 0.5 * k, 0.0);
    t.twist_angle[c] = 10 * k;
    t.contact_radius[c] = 0.1 * k;
  }
  // old 0 -> 2, 1 -> 0, 2 -> 1: (0,1) -> (0,2) flipped, (0,2) -> (1,2) flipped, (1,2) -> (0,1) kept.
  t.renumber({2, 0, 1});
  ASSERT_EQ(t.first, (std::vector<Index>{0, 0, 1}));
  ASSERT_EQ(t.second, (std::vector<Index>{1, 2, 2}));
  // (0,1) was old (1,2), c = 2, kept as is.
  EXPECT_EQ(t.tangential_displacement[0], Vec3(3, 6, 9));
  EXPECT_EQ(t.rolling_angle[0], Vec3(-3, 1.5, 0));
  // (0,2) was old (0,1), c = 0, seen from the other grain: j's motion relative to i changes sign.
  EXPECT_EQ(t.tangential_displacement[1], Vec3(-1, -2, -3));
  EXPECT_EQ(t.rolling_angle[1], Vec3(1, -0.5, 0));
  // (1,2) was old (0,2), c = 1.
  EXPECT_EQ(t.tangential_displacement[2], Vec3(-2, -4, -6));
  // The twist (about n, which flips too) and the contact radius do not change.
  EXPECT_EQ(t.twist_angle, (std::vector<Real>{30, 10, 20}));
  EXPECT_EQ(t.contact_radius, (std::vector<Real>{0.1 * 3, 0.1 * 1, 0.1 * 2}));
}

// The sheared packing with its grains in a random memory order (ids move
// with them).
Particles shuffled(const Particles& p) {
  std::vector<std::size_t> order(p.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::mt19937_64 rng(3);
  std::shuffle(order.begin(), order.end(), rng);
  Particles q = p;
  q.permute(order);
  return q;
}

// Index of each id in p.
std::vector<std::size_t> index_of_id(const Particles& p) {
  std::vector<std::size_t> at(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) at[static_cast<std::size_t>(p.id[i])] = i;
  return at;
}

struct SortCase {
  const char* name;
  std::vector<std::string> overrides;
};

class SortedRun : public ::testing::TestWithParam<SortCase> {};

TEST_P(SortedRun, EqualsTheUnsortedRunGrainByGrainUpToRoundOff) {
  const thermal_test::Packing& pk = sheared_packing();
  const Particles start = shuffled(pk.particles);
  auto config = [&](long sort_every) {
    std::vector<std::string> o = {"grains.count=300",      "grains.seed=7",
                                  "material.rolling=true", "material.twisting=true",
                                  "thermal.enabled=true",  "numerics.sort_every=" + std::to_string(sort_every)};
    o.insert(o.end(), GetParam().overrides.begin(), GetParam().overrides.end());
    return parse_config("", o, "<grain sort test>");
  };
  Simulation sorted(config(40), start, pk.cell), unsorted(config(0), start, pk.cell);
  for (Simulation* s : {&sorted, &unsorted}) {
    s->thermal().fixed[17] = 1;  // a thermostatted grain moves with its index
    s->start_shear();
  }
  const int steps = 300;
  for (int k = 0; k < steps; ++k) {
    sorted.step();
    unsorted.step();
  }
  EXPECT_EQ(sorted.last_sort_step(), 280);
  EXPECT_EQ(unsorted.last_sort_step(), 0);

  const Particles& a = sorted.particles();
  const Particles& b = unsorted.particles();
  ASSERT_EQ(b.id, start.id);  // never sorted: the start order
  // The sort did reorder: memory order is spatial, not the shuffled one.
  std::size_t moved = 0;
  for (std::size_t i = 0; i < a.size(); ++i) moved += a.id[i] != b.id[i] ? 1 : 0;
  EXPECT_GT(moved, a.size() / 2);
  std::vector<Index> ids = a.id;
  std::sort(ids.begin(), ids.end());
  std::vector<Index> all(a.size());
  std::iota(all.begin(), all.end(), Index{0});
  ASSERT_EQ(ids, all);  // still a permutation of the ids

  const std::vector<std::size_t> in_a = index_of_id(a), in_b = index_of_id(b);
  const Real L = pk.cell.lengths().maxCoeff();
  Real v_scale = 0, w_scale = 0, t_scale = 0;
  for (std::size_t i = 0; i < b.size(); ++i) {
    v_scale = std::max(v_scale, b.velocity[i].norm());
    w_scale = std::max(w_scale, b.angular_velocity[i].norm());
  }
  for (Real th : unsorted.thermal().theta) t_scale = std::max(t_scale, std::abs(th));
  ASSERT_GT(t_scale, 0.0);
  const std::size_t n = a.size(), fields = sorted.thermal().fields();
  for (std::size_t id = 0; id < n; ++id) {
    const std::size_t i = in_a[id], j = in_b[id];
    ASSERT_LT((a.position[i] - b.position[j]).norm(), 1e-10 * L) << "id " << id;
    ASSERT_LT((a.velocity[i] - b.velocity[j]).norm(), 1e-7 * v_scale) << "id " << id;
    ASSERT_LT((a.angular_velocity[i] - b.angular_velocity[j]).norm(), 1e-7 * w_scale) << "id " << id;
    ASSERT_NEAR(a.diameter[i], b.diameter[j], 1e-12 * b.diameter[j]);  // (thermal expansion: T to round-off)
    ASSERT_EQ(sorted.thermal().fixed[i], unsorted.thermal().fixed[j]);
    for (std::size_t f = 0; f < fields; ++f)
      ASSERT_NEAR(sorted.thermal().theta[f * n + i], unsorted.thermal().theta[f * n + j], 1e-9 * t_scale)
          << "id " << id << " field " << f;
  }
  EXPECT_NEAR(sorted.heat_generated(), unsorted.heat_generated(), 1e-9 * std::abs(unsorted.heat_generated()));
  EXPECT_NEAR(sorted.external_work(), unsorted.external_work(), 1e-9 * std::abs(unsorted.external_work()));
}

INSTANTIATE_TEST_SUITE_P(Cases, SortedRun,
                         ::testing::Values(SortCase{"tensor",
                                                    {"thermal.measure_tensor=true", "thermal.integrator=\"explicit\""}},
                                           // the shear-heating deposit carried between thermal solves
                                           SortCase{"shear_heating_cvode",
                                                    {"thermal.gradient=[0.2, 1.0, 0.0]", "heating.shear_heating=true",
                                                     "thermal.ambient_coefficient=0.01", "thermal.integrator=\"cvode\"",
                                                     "thermal.solve_every=3"}},
                                           // the reference diameters of thermal expansion
                                           SortCase{"expansion",
                                                    {"material.thermal_expansion=1e-3", "heating.hot_slab_from=0.4",
                                                     "heating.hot_slab_to=0.6", "heating.hot_slab_temperature=1.0"}}),
                         [](const ::testing::TestParamInfo<SortCase>& info) { return std::string(info.param.name); });

TEST(Snapshot, RowsAreInIdOrderAndContactsReferToRows) {
  // A memory order unrelated to the ids, as after a re-sort.
  const thermal_test::Packing& pk = sheared_packing();
  Particles p = shuffled(pk.particles);
  for (Vec3& v : p.velocity) v.setZero();  // no damping: every contact's normal force is its Hertz repulsion
  const LeesEdwardsCell& cell = pk.cell;
  Config config =
      parse_config("", {"grains.count=300", "thermal.enabled=true", "thermal.gradient=[0, 1, 0]"}, "<snapshot test>");
  NeighborList list(p.max_diameter(), 0.1);
  ContactTable table;
  test::build_table(p, cell, list, table);
  ContactRecorder contacts;
  compute_contact_forces(p, cell, table, contact_model_from({}, 0.0), 0.0, contacts);
  ASSERT_GT(contacts.first.size(), p.size());
  ThermalState thermal(p.size(), {Vec3(0, 1, 0)});
  for (std::size_t i = 0; i < p.size(); ++i) thermal.theta[i] = static_cast<Real>(p.id[i]);  // T tells the id

  const std::string path = (std::filesystem::temp_directory_path() / "granheat_snapshot_order.h5").string();
  {
    OutputWriter out(path, output_header(config, DerivedParameters{}));
    Measurement m;
    m.lengths = cell.lengths();
    out.write_snapshot(m, p, contacts, &thermal);
  }
  const io::Hdf5File h5 = io::Hdf5File::open_read(path);
  const std::string g = "/snapshots/000000";
  const std::vector<std::int64_t> ids = h5.read_int(g + "/ids");
  const std::vector<double> x = h5.read_double(g + "/positions"), d = h5.read_double(g + "/diameters");
  const std::vector<double> temperature = h5.read_double(g + "/temperature");
  const std::vector<std::int64_t> pairs = h5.read_int(g + "/contacts/pairs");
  const std::vector<double> branch = h5.read_double(g + "/contacts/branch");
  const std::vector<double> fn = h5.read_double(g + "/contacts/normal_force");
  const std::size_t n = p.size(), m = contacts.first.size();
  ASSERT_EQ(ids.size(), n);
  ASSERT_EQ(pairs.size(), 2 * m);
  const std::vector<std::size_t> at = index_of_id(p);
  for (std::size_t k = 0; k < n; ++k) {
    ASSERT_EQ(ids[k], static_cast<std::int64_t>(k));
    const std::size_t i = at[k];
    ASSERT_EQ(Vec3(x[3 * k], x[3 * k + 1], x[3 * k + 2]), p.position[i]);
    ASSERT_EQ(d[k], p.diameter[i]);
    ASSERT_DOUBLE_EQ(temperature[k], p.position[i].y() + static_cast<Real>(k));
  }
  // Every contact: rows i < j, sorted, r_c = x_j - x_i at j's nearest image,
  // the normal force on j from i pushing j away from i; the same set of pairs
  // as a brute-force search (in ids).
  std::vector<std::pair<Index, Index>> written;
  for (std::size_t c = 0; c < m; ++c) {
    const auto i = static_cast<std::size_t>(pairs[2 * c]), j = static_cast<std::size_t>(pairs[2 * c + 1]);
    ASSERT_LT(i, j);
    if (c > 0) {
      ASSERT_LT(std::make_pair(pairs[2 * c - 2], pairs[2 * c - 1]), std::make_pair(pairs[2 * c], pairs[2 * c + 1]));
    }
    const Vec3 r(branch[3 * c], branch[3 * c + 1], branch[3 * c + 2]);
    const Vec3 expected = cell.nearest_image(p.position[at[i]], p.position[at[j]]).branch;
    ASSERT_LT((r - expected).norm(), 1e-12) << "contact " << c;
    ASSERT_GT(Vec3(fn[3 * c], fn[3 * c + 1], fn[3 * c + 2]).dot(r), 0.0) << "contact " << c;
    written.emplace_back(static_cast<Index>(i), static_cast<Index>(j));
  }
  std::vector<std::pair<Index, Index>> brute;
  for (const auto& [i, j] : test::contact_pairs(p, cell)) {
    const Index a = p.id[static_cast<std::size_t>(i)], b = p.id[static_cast<std::size_t>(j)];
    brute.emplace_back(std::min(a, b), std::max(a, b));
  }
  std::sort(brute.begin(), brute.end());
  EXPECT_EQ(written, brute);
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace granheat
