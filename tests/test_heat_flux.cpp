// measure_heat_flux (PHYSICS.md 5) on hand-made states, and an end-to-end
// thermal run through run_simulation and its HDF5 output.
#include "granheat/measure/heat_flux.hpp"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "granheat/app/run.hpp"
#include "granheat/core/parallel.hpp"
#include "granheat/io/hdf5_file.hpp"
#include "thermal_support.hpp"

namespace granheat {
namespace {

using thermal_test::add_contact;
using thermal_test::random_unit;

// Grains at random positions in a sheared cell, with random velocities.
struct HandMade {
  std::mt19937_64 rng{11};
  LeesEdwardsCell cell{Vec3(3.0, 4.0, 5.0), 0.7};
  Particles p;
  explicit HandMade(std::size_t n) {
    std::uniform_real_distribution<Real> u(0.0, 1.0);
    cell.set_shear_offset(1.1);
    for (std::size_t i = 0; i < n; ++i) {
      const Vec3 x(3.0 * u(rng), 4.0 * u(rng), 5.0 * u(rng));
      p.add(x, 0.8 + 0.4 * u(rng), 1.0, 1.0, 1.0);
      p.velocity.back() = Vec3(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5);
    }
  }
  [[nodiscard]] Vec3 peculiar(std::size_t i) const {
    const Real mean_flow = cell.shear_rate() * (p.position[i].y() - 0.5 * cell.lengths().y());
    return p.velocity[i] - mean_flow * Vec3::UnitX();
  }
};

// q_adv = (1/V) sum_i C_i theta_i v'_i with v' the velocity relative to the
// mean shear flow gamma_dot (y - Ly/2) e_x; no contacts, no conductive flux.
TEST(HeatFlux, AdvectiveFluxIsCapacityThetaPeculiarVelocity) {
  HandMade h(25);
  std::uniform_real_distribution<Real> u(0.0, 1.0);
  ThermalState s(2, {random_unit(h.rng), Vec3(0.0, 0.0, 0.0)});
  for (std::size_t i = 0; i < s.grains; ++i) s.capacity[i] = 0.2 + u(h.rng);
  // Exchanging heat with the ambient, no grain floats (floating_clusters.hpp):
  // each theta counts as it is.
  for (Real& a : s.ambient_conductance) a = 0.1;
  for (Real& t : s.theta) t = u(h.rng) - 0.3;
  const ThermalMeasurement m = measure_heat_flux(s, ThermalNetwork{}, h.p, h.cell);
  ASSERT_EQ(m.fields, 2u);
  EXPECT_FALSE(m.tensor);
  for (std::size_t f = 0; f < 2; ++f) {
    Vec3 expected = Vec3::Zero();
    for (std::size_t i = 0; i < s.grains; ++i) expected += s.capacity[i] * s.field(f)[i] * h.peculiar(i);
    expected /= h.cell.volume();
    EXPECT_LT((m.q_adv[f] - expected).norm(), 1e-15 * (1 + expected.norm())) << "field " << f;
    EXPECT_EQ(m.q_cond[f], Vec3::Zero());
  }
  const Vec3& g = s.gradient[0];
  EXPECT_NEAR(m.k_along_gradient[0], -m.q_adv[0].dot(g) / g.squaredNorm(), 1e-15);
  EXPECT_TRUE(std::isnan(m.k_along_gradient[1]));  // G = 0: undefined

  // Grains moving with the mean shear flow carry no advective flux.
  for (std::size_t i = 0; i < s.grains; ++i)
    h.p.velocity[i] = h.cell.shear_rate() * (h.p.position[i].y() - 0.5 * h.cell.lengths().y()) * Vec3::UnitX();
  const ThermalMeasurement still = measure_heat_flux(s, ThermalNetwork{}, h.p, h.cell);
  EXPECT_LT(still.q_adv[0].norm(), 1e-16);
}

// A ring through grains first..first+count-1 whose branch vectors add up
// to `closure`: Lx e_x wraps the cell (percolates), zero does not.
void add_ring(ThermalNetwork& net, Index first, Index count, const Vec3& closure, std::mt19937_64& rng) {
  std::uniform_real_distribution<Real> u(-0.3, 0.3);
  Vec3 sum = Vec3::Zero();
  for (Index k = 0; k < count; ++k) {
    Vec3 r(u(rng), u(rng), u(rng));
    if (k == count - 1) r = closure - sum;
    sum += r;
    add_contact(net, first + k, first + (k + 1) % count, 0.5, r);
  }
}

// Grains 0..11 percolate (a ring wrapping the cell along x); 12..15 are a
// floating loop, 16..17 a floating pair, 18 and 19 rattlers.
ThermalNetwork percolating_ring_with_floating_clusters(const LeesEdwardsCell& cell, std::mt19937_64& rng) {
  ThermalNetwork net;
  add_ring(net, 0, 12, cell.lengths().x() * Vec3::UnitX(), rng);
  add_ring(net, 12, 4, Vec3::Zero(), rng);
  add_contact(net, 16, 17, 0.7, Vec3(0.4, 0.5, -0.2));
  return net;
}

// theta of a floating cluster is defined up to a constant of its own (no
// conduction ties it to the rest): q_adv, and with it k_along_gradient and
// k_direct, must not change when that constant does, while the raw
// sum_i C_i theta_i v'_i would (the floating grains' C v' do not cancel).
TEST(HeatFlux, AdvectiveFluxIgnoresTheConstantOfFloatingClusters) {
  HandMade h(20);
  std::uniform_real_distribution<Real> u(0.0, 1.0);
  const ThermalNetwork net = percolating_ring_with_floating_clusters(h.cell, h.rng);
  ThermalState s(20, {Vec3(0.3, 1.0, 0.0), Vec3(0.0, 0.2, 1.0), Vec3(1.0, 0.0, 0.4)});
  for (std::size_t i = 0; i < s.grains; ++i) s.capacity[i] = 0.2 + u(h.rng);
  for (Real& t : s.theta) t = u(h.rng) - 0.5;
  const ThermalMeasurement before = measure_heat_flux(s, net, h.p, h.cell);

  const std::vector<std::pair<std::vector<std::size_t>, Real>> shifts = {
      {{12, 13, 14, 15}, 2.5}, {{16, 17}, -1.75}, {{18}, 4.0}, {{19}, -3.0}};
  Vec3 raw_change = Vec3::Zero();  // field 0's change of the raw sum
  for (const auto& [grains, constant] : shifts)
    for (const std::size_t i : grains) {
      for (std::size_t f = 0; f < 3; ++f) s.field(f)[i] += constant;
      raw_change += s.capacity[i] * constant * h.peculiar(i) / h.cell.volume();
    }
  ASSERT_GT(raw_change.norm(), 1e-2 * before.q_adv[0].norm());  // the raw sum would move
  const ThermalMeasurement after = measure_heat_flux(s, net, h.p, h.cell);
  for (std::size_t f = 0; f < 3; ++f) {
    EXPECT_LT((after.q_adv[f] - before.q_adv[f]).norm(), 1e-14 * (1 + before.q_adv[f].norm())) << "field " << f;
    EXPECT_LT((after.q_cond[f] - before.q_cond[f]).norm(), 1e-14 * (1 + before.q_cond[f].norm())) << "field " << f;
    EXPECT_NEAR(after.k_along_gradient[f], before.k_along_gradient[f], 1e-13);
  }
  ASSERT_TRUE(after.tensor);
  EXPECT_LT((after.k_direct - before.k_direct).norm(), 1e-13 * before.k_direct.norm());

  // The floating grains carry only theta relative to their cluster's mean.
  Vec3 expected = Vec3::Zero();
  const Real* th = s.field(0);
  for (std::size_t i = 0; i < 12; ++i) expected += s.capacity[i] * th[i] * h.peculiar(i);
  for (const auto& [grains, constant] : shifts) {
    Real heat = 0, capacity = 0;
    for (const std::size_t i : grains) {
      heat += s.capacity[i] * th[i];
      capacity += s.capacity[i];
    }
    for (const std::size_t i : grains) expected += s.capacity[i] * (th[i] - heat / capacity) * h.peculiar(i);
  }
  expected /= h.cell.volume();
  EXPECT_LT((after.q_adv[0] - expected).norm(), 1e-14 * (1 + expected.norm()));
}

// A system whose grains all belong to the percolating network has no
// floating cluster: q_adv is the plain sum_i C_i theta_i v'_i / V, bit for
// bit as before the floating-cluster correction.
TEST(HeatFlux, ConnectedSystemKeepsThePlainAdvectiveSum) {
  HandMade h(16);
  std::uniform_real_distribution<Real> u(0.0, 1.0);
  ThermalNetwork net;
  add_ring(net, 0, 16, h.cell.lengths().y() * Vec3::UnitY() + h.cell.shear_offset() * Vec3::UnitX(), h.rng);
  ThermalState s(16, {Vec3(0.3, 1.0, 0.0)});
  for (std::size_t i = 0; i < s.grains; ++i) s.capacity[i] = 0.2 + u(h.rng);
  for (Real& t : s.theta) t = u(h.rng) - 0.5;
  const ThermalMeasurement m = measure_heat_flux(s, net, h.p, h.cell);
  const Vec3 plain = parallel_sum(s.grains, 1, Vec3(Vec3::Zero()), [&](std::size_t i) -> Vec3 {
    return s.capacity[i] * s.theta[i] * h.cell.peculiar_velocity(h.p.velocity[i], h.p.position[i]);
  });
  EXPECT_EQ(m.q_adv[0], Vec3(plain / h.cell.volume()));
  EXPECT_GT(m.q_adv[0].norm(), 0.0);
}

// One contact across the Lees-Edwards boundary: the flow H (T_i - T_j),
// with T_j the temperature G . x + theta of j's nearest image, runs from the
// hotter grain to the colder one, and q_cond = phi r_c / V.
TEST(HeatFlux, ConductiveFluxRunsFromHotToColdAcrossTheBoundary) {
  LeesEdwardsCell cell(Vec3(4.0, 5.0, 6.0), 0.0);
  cell.set_shear_offset(1.3);
  Particles p;
  p.add(Vec3(0.3, 0.2, 3.0), 1.0, 1.0, 1.0, 1.0);
  p.add(Vec3(0.9, 4.6, 3.1), 1.0, 1.0, 1.0, 1.0);  // its image below sits at x = 0.9 - 1.3
  const PairImage img = cell.nearest_image(p.position[0], p.position[1]);
  ASSERT_EQ(img.image_y, -1);
  const Vec3 image_position = p.position[1] + Vec3(-cell.shear_offset(), -cell.lengths().y(), 0.0);
  ASSERT_LT((img.branch - (image_position - p.position[0])).norm(), 1e-14);

  const Vec3 g(0.5, -0.25, 0.1);
  ThermalState s(2, {g});  // two grains, one field
  s.theta = {1.0, -2.0};
  ThermalNetwork net;
  const Real h = 0.4;
  add_contact(net, 0, 1, h, img.branch);
  const Real t_i = g.dot(p.position[0]) + s.theta[0];
  const Real t_j = g.dot(image_position) + s.theta[1];
  const Real phi = h * (t_i - t_j);  // from i to j
  const ThermalMeasurement m = measure_heat_flux(s, net, p, cell);
  const Vec3 expected = phi * img.branch / cell.volume();
  EXPECT_LT((m.q_cond[0] - expected).norm(), 1e-15);
  // Heat flows down the temperature difference: along r_c when i is hotter.
  EXPECT_GT((t_i - t_j) * m.q_cond[0].dot(img.branch), 0.0);
}

// k_direct from three non-orthogonal, non-axis gradients. With theta
// linear in the gradient, theta_{f,i} = G_f . w_i, every flux is linear in
// G_f: q_f = -K G_f with
//   K = (1/V) [ sum_c H_c r_c (r_c + w_j - w_i)^T - sum_i C_i v'_i w_i^T ]
// (conductive plus advective part; not symmetric). The measurement must
// return K for any invertible choice of the G_f.
TEST(HeatFlux, DirectTensorFromIndependentGradients) {
  HandMade h(30);
  std::uniform_real_distribution<Real> u(0.0, 1.0);
  ThermalNetwork net = thermal_test::random_network(h.p.size(), 60, h.rng);
  std::vector<Vec3> w(h.p.size());
  std::vector<Real> capacity(h.p.size());
  for (std::size_t i = 0; i < w.size(); ++i) {
    w[i] = Vec3(u(h.rng) - 0.5, u(h.rng) - 0.5, u(h.rng) - 0.5);
    capacity[i] = 0.5 + u(h.rng);
  }
  Mat3 k_cond = Mat3::Zero(), k_adv = Mat3::Zero();
  for (std::size_t c = 0; c < net.size(); ++c) {
    const Index i = net.first[c], j = net.second[c];
    k_cond += net.conductance[c] * net.branch[c] * (net.branch[c] + w[j] - w[i]).transpose();
  }
  for (std::size_t i = 0; i < w.size(); ++i) k_adv -= capacity[i] * h.peculiar(i) * w[i].transpose();
  k_cond /= h.cell.volume();
  k_adv /= h.cell.volume();
  const Mat3 expected = k_cond + k_adv;
  ASSERT_GT((expected - expected.transpose()).norm(), 1e-2 * expected.norm());  // a real test of the ordering

  for (int trial = 0; trial < 3; ++trial) {
    std::vector<Vec3> gradients;
    for (int f = 0; f < 3; ++f) gradients.push_back((0.5 + u(h.rng)) * random_unit(h.rng));
    ThermalState s(h.p.size(), gradients);
    s.capacity = capacity;
    for (std::size_t f = 0; f < 3; ++f)
      for (std::size_t i = 0; i < s.grains; ++i) s.field(f)[i] = gradients[f].dot(w[i]);
    const ThermalMeasurement m = measure_heat_flux(s, net, h.p, h.cell);
    ASSERT_TRUE(m.tensor);
    EXPECT_LT((m.k_direct - expected).norm(), 1e-12 * expected.norm()) << "trial " << trial;
    EXPECT_LT((m.k_direct_cond - k_cond).norm(), 1e-12 * k_cond.norm()) << "trial " << trial;
    for (int f = 0; f < 3; ++f) {
      const Vec3& g = gradients[f];
      EXPECT_NEAR(m.k_along_gradient[f], g.dot(expected * g) / g.squaredNorm(), 1e-12 * expected.norm());
      EXPECT_NEAR(m.k_cond_along_gradient[f], g.dot(k_cond * g) / g.squaredNorm(), 1e-12 * k_cond.norm());
    }
    // Principal values of the symmetric part, in the shear plane.
    const Mat3 sym = 0.5 * (expected + expected.transpose());
    const Eigen::Vector2d eig = Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(sym.topLeftCorner<2, 2>()).eigenvalues();
    EXPECT_NEAR(m.principal_k_direct.major, eig[1], 1e-12 * expected.norm());
    EXPECT_NEAR(m.principal_k_direct.minor, eig[0], 1e-12 * expected.norm());
    EXPECT_NEAR(m.principal_k_direct.zz, sym(2, 2), 1e-12 * expected.norm());
  }
}

// With theta = 0 the flux is -(1/V) sum H r (r . G): k_direct = k_sum.
TEST(HeatFlux, ZeroFluctuationGivesConductanceSum) {
  HandMade h(20);
  for (auto& v : h.p.velocity) v.setZero();
  ThermalNetwork net = thermal_test::random_network(h.p.size(), 30, h.rng);
  ThermalState s(h.p.size(), {Vec3(1, 1, 0), Vec3(0, 1, 1), Vec3(1, 0, 1)});
  const ThermalMeasurement m = measure_heat_flux(s, net, h.p, h.cell);
  const Mat3 k_sum = thermal_test::network_k_sum(net, h.cell.volume());
  ASSERT_TRUE(m.tensor);
  EXPECT_LT((m.k_direct - k_sum).norm(), 1e-13 * k_sum.norm());
}

TEST(HeatFlux, DependentGradientsGiveNoTensor) {
  HandMade h(10);
  ThermalNetwork net = thermal_test::random_network(h.p.size(), 10, h.rng);
  ThermalState s(h.p.size(), {Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(1, 1, 0)});  // coplanar
  const ThermalMeasurement m = measure_heat_flux(s, net, h.p, h.cell);
  EXPECT_EQ(m.fields, 3u);
  EXPECT_FALSE(m.tensor);
  for (Real k : m.k_along_gradient) EXPECT_TRUE(std::isfinite(k));
}

// ------------------------------------------------------------ end to end

namespace fs = std::filesystem;

class HeatFluxEndToEnd : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("granheat_thermal_run_" + std::to_string(std::random_device{}()));
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ignored;
    fs::remove_all(dir_, ignored);
  }
  fs::path dir_;
};

// The default config, small and short, with the thermal model on in tensor
// mode: finite k_direct, and the documented thermal datasets in the file.
TEST_F(HeatFluxEndToEnd, RunWritesTheThermalDatasets) {
  const std::string file = (dir_ / "thermal.h5").string();
  const std::string text = [] {
    std::ifstream in(std::string(GRANHEAT_SOURCE_DIR) + "/configs/default.toml");
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
  }();
  ASSERT_FALSE(text.empty());
  const Config config = parse_config(
      text,
      {"grains.count=200", "loading.strain=0.06", "output.every_strain=0.02", "output.snapshot_every_strain=0.03",
       "thermal.enabled=true", "thermal.measure_tensor=true", "output.file=\"" + file + "\""},
      "default.toml");
  std::ostringstream log;
  const RunSummary summary = run_simulation(config, log);
  ASSERT_GT(summary.rows, 0);
  ASSERT_GT(summary.snapshots, 0);

  const io::Hdf5File h5 = io::Hdf5File::open_read(file);
  const auto rows = static_cast<std::uint64_t>(summary.rows);
  std::vector<std::uint64_t> shape;
  auto expect_finite = [](const std::vector<double>& v, const std::string& what) {
    for (double x : v) ASSERT_TRUE(std::isfinite(x)) << what;
  };
  for (const char* name : {"q_cond", "q_adv"}) {
    const auto v = h5.read_double(std::string("/timeseries/") + name, &shape);
    EXPECT_EQ(shape, (std::vector<std::uint64_t>{rows, 3, 3})) << name;
    expect_finite(v, name);
  }
  const auto k = h5.read_double("/timeseries/k_direct", &shape);
  EXPECT_EQ(shape, (std::vector<std::uint64_t>{rows, 3, 3}));
  expect_finite(k, "k_direct");
  const auto k_sum = h5.read_double("/timeseries/k_sum");
  for (std::uint64_t r = 0; r < rows; ++r)
    for (int a = 0; a < 3; ++a) {
      // The field relaxed during the preparation: conduction along every
      // axis, below the affine bound k_sum within the unsteadiness.
      EXPECT_GT(k[9 * r + 4 * a], 0.0);
      EXPECT_LT(k[9 * r + 4 * a], 1.2 * k_sum[9 * r + 4 * a]);
    }
  std::vector<double> k1, k2;
  for (const char* name : {"k_direct1", "k_direct2", "beta_k_direct"}) {
    const auto v = h5.read_double(std::string("/timeseries/") + name, &shape);
    EXPECT_EQ(shape, (std::vector<std::uint64_t>{rows})) << name;
    expect_finite(v, name);
    if (std::string(name) == "k_direct1") k1 = v;
    if (std::string(name) == "k_direct2") k2 = v;
  }
  for (std::uint64_t r = 0; r < rows; ++r) EXPECT_GE(k1[r], k2[r]);

  const std::vector<std::string> snaps = h5.list_children("/snapshots");
  ASSERT_EQ(snaps.size(), static_cast<std::size_t>(summary.snapshots));
  for (const std::string& snap : snaps) {
    const std::string g = "/snapshots/" + snap;
    const auto t = h5.read_double(g + "/temperature", &shape);
    EXPECT_EQ(shape, (std::vector<std::uint64_t>{200, 3})) << snap;
    expect_finite(t, snap + " temperature");
    const auto ks = h5.read_double(g + "/k_direct", &shape);
    EXPECT_EQ(shape, (std::vector<std::uint64_t>{3, 3})) << snap;
    expect_finite(ks, snap + " k_direct");
  }
  // The last row and the last snapshot are the same measurement.
  const auto last = h5.read_double("/snapshots/" + snaps.back() + "/k_direct");
  for (int a = 0; a < 9; ++a) EXPECT_DOUBLE_EQ(last[a], k[9 * (rows - 1) + a]);
  const auto temperature = h5.read_double("/snapshots/" + snaps.back() + "/temperature");
  const auto mean_t = h5.read_double("/timeseries/mean_temperature", &shape);
  EXPECT_EQ(shape, (std::vector<std::uint64_t>{rows, 3}));
  for (int f = 0; f < 3; ++f) {
    double mean = 0;
    for (std::size_t i = 0; i < 200; ++i) mean += temperature[3 * i + f];
    EXPECT_NEAR(mean / 200, mean_t[3 * (rows - 1) + f], 1e-12 * (1 + std::abs(mean / 200)));
  }
}

}  // namespace
}  // namespace granheat
