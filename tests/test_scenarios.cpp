// Heating scenarios (configs/scenarios, PHYSICS.md 6): every config passes
// `granheat check`; each is loaded with --set-style overrides shrinking it
// (grains, strain or duration, a shorter relaxation), run through
// run_simulation into a scratch directory and checked against its physics:
//   shear_heating              energy budget closes, heat content = heat_generated
//   hot_layer_relaxation       first Fourier mode decays at k_direct_yy q^2 / c_v
//   two_slab                   (P/2) / (Lx Lz |dT/dy|) = k_direct_yy of the packing
//   ambient_cooling            mean T follows exp(-t sum h_i / sum C_i)
//   thermal_expansion_cycling  d/d0 - 1 = alpha (T - T0), sigma_yy held, compaction
//   gradient_shear             k_direct <= k_sum under shear
// plus the heating cross-key checks of the config.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "granheat/app/run.hpp"
#include "granheat/app/simulation.hpp"
#include "granheat/core/error.hpp"
#include "granheat/io/hdf5_file.hpp"
#include "granheat/scenario/config.hpp"
#include "granheat/scenario/sample.hpp"

namespace granheat {
namespace {

namespace fs = std::filesystem;

std::string scenario_path(const std::string& name) {
  return std::string(GRANHEAT_SOURCE_DIR) + "/configs/scenarios/" + name + ".toml";
}

const fs::path& scratch_dir() {
  static const fs::path dir = [] {
    fs::path d = fs::temp_directory_path() / ("granheat_scenarios_" + std::to_string(::getpid()));
    fs::create_directories(d);
    return d;
  }();
  return dir;
}

// Removes the scratch directory when the test program ends.
class ScratchCleanup : public ::testing::Environment {
 public:
  void TearDown() override {
    std::error_code ignored;
    fs::remove_all(scratch_dir(), ignored);
  }
};
[[maybe_unused]] const ::testing::Environment* const kCleanup = ::testing::AddGlobalTestEnvironment(new ScratchCleanup);

std::vector<std::string> operator+(std::vector<std::string> a, const std::vector<std::string>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

// The shrinking common to every run here: a quarter of the default
// relaxation after the compression.
const std::vector<std::string> kQuick = {"preparation.relax_time=50", "output.progress_every_seconds=1e9"};

struct Snapshot {
  double time = 0, strain = 0, Lx = 0, Ly = 0, Lz = 0;
  std::vector<double> diameter, temperature;  // temperature: field 0
  std::vector<std::int64_t> pairs;            // M x 2
  std::vector<double> contact_radius;
  [[nodiscard]] double volume() const { return Lx * Ly * Lz; }
  [[nodiscard]] std::vector<int> contacts_per_grain() const {
    std::vector<int> c(diameter.size(), 0);
    for (std::int64_t p : pairs) ++c[static_cast<std::size_t>(p)];
    return c;
  }
};

struct Output {
  Config config;
  RunSummary summary;
  std::string log;
  io::Hdf5File h5;

  [[nodiscard]] std::vector<double> series(const std::string& name) const {
    return h5.read_double("/timeseries/" + name);
  }
  // Component [a][b] of a T x 3 x 3 series.
  [[nodiscard]] std::vector<double> series(const std::string& name, int a, int b) const {
    const std::vector<double> all = series(name);
    std::vector<double> out;
    for (std::size_t r = 0; 9 * r < all.size(); ++r) out.push_back(all[9 * r + 3 * a + b]);
    return out;
  }
  [[nodiscard]] std::vector<std::string> snapshots() const { return h5.list_children("/snapshots"); }
  [[nodiscard]] Snapshot snapshot(const std::string& name) const {
    const std::string g = "/snapshots/" + name;
    Snapshot s;
    s.time = h5.read_attribute_double(g, "time");
    s.strain = h5.read_attribute_double(g, "strain");
    s.Lx = h5.read_attribute_double(g, "Lx");
    s.Ly = h5.read_attribute_double(g, "Ly");
    s.Lz = h5.read_attribute_double(g, "Lz");
    s.diameter = h5.read_double(g + "/diameters");
    std::vector<std::uint64_t> shape;
    const std::vector<double> t = h5.read_double(g + "/temperature", &shape);
    const std::size_t fields = shape.size() == 2 ? shape[1] : 1;
    for (std::size_t i = 0; i < s.diameter.size(); ++i) s.temperature.push_back(t[i * fields]);
    s.pairs = h5.read_int(g + "/contacts/pairs");
    s.contact_radius = h5.read_double(g + "/contacts/contact_radius");
    return s;
  }
};

// Loads configs/scenarios/NAME.toml with the overrides, writes to the scratch
// directory as TAG.h5, runs it.
Output run_scenario(const std::string& name, const std::vector<std::string>& overrides, const std::string& tag) {
  const std::string file = (scratch_dir() / (tag + ".h5")).string();
  Config config =
      load_config(scenario_path(name), overrides + std::vector<std::string>{"output.file=\"" + file + "\""});
  std::ostringstream log;
  RunSummary summary = run_simulation(config, log);
  return Output{config, summary, log.str(), io::Hdf5File::open_read(file)};
}

double mean(const std::vector<double>& v, std::size_t from = 0) {
  double s = 0;
  for (std::size_t i = from; i < v.size(); ++i) s += v[i];
  return s / static_cast<double>(v.size() - from);
}

// Least-squares line y = a + b x; returns b.
double slope(const std::vector<double>& x, const std::vector<double>& y) {
  const double mx = mean(x), my = mean(y);
  double sxy = 0, sxx = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    sxy += (x[i] - mx) * (y[i] - my);
    sxx += (x[i] - mx) * (x[i] - mx);
  }
  return sxy / sxx;
}

double grain_mass(const Config& c, double d) { return c.material.density * std::numbers::pi * d * d * d / 6.0; }

// ------------------------------------------------------------------ configs

const std::vector<std::string> kScenarios = {"gradient_shear", "shear_heating",   "hot_layer_relaxation",
                                             "two_slab",       "ambient_cooling", "thermal_expansion_cycling"};

// Every scenario config exists, opens with a comment block saying what it
// models, passes `granheat check` (the binary, exit code 0) and has the
// thermal model on.
TEST(ScenarioConfigs, EveryConfigPassesGranheatCheck) {
  for (const std::string& name : kScenarios) {
    const std::string path = scenario_path(name);
    ASSERT_TRUE(fs::exists(path)) << path;
    std::ifstream in(path);
    std::string first;
    std::getline(in, first);
    EXPECT_EQ(first.rfind("# ", 0), 0u) << path << ": starts with a comment block";
    const Config c = load_config(path);
    EXPECT_TRUE(c.thermal.enabled) << name;
    const std::string cmd = std::string(GRANHEAT_BINARY) + " check '" + path + "' > /dev/null 2>&1";
    EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
  }
}

// The heating keys need the thermal model and consistent slabs; each error
// names the key.
TEST(ScenarioConfigs, HeatingCrossChecksNameTheKey) {
  auto key_of = [](const std::string& name, const std::vector<std::string>& overrides) -> std::string {
    try {
      load_config(scenario_path(name), overrides);
    } catch (const ConfigError& e) {
      return e.key;
    }
    return "(accepted)";
  };
  EXPECT_EQ(key_of("shear_heating", {"thermal.enabled=false"}), "heating");
  EXPECT_EQ(key_of("hot_layer_relaxation", {"thermal.enabled=false", "output.profile_bins=0"}), "heating");
  EXPECT_EQ(key_of("two_slab", {"thermal.enabled=false", "output.profile_bins=0"}), "heating");
  EXPECT_EQ(
      key_of("hot_layer_relaxation", {"thermal.enabled=false", "heating.hot_slab_to=0.0", "heating.hot_slab_from=0.0"}),
      "output.profile_bins");
  EXPECT_EQ(key_of("thermal_expansion_cycling", {"thermal.enabled=false", "heating.ambient_cycle_amplitude=0"}),
            "material.thermal_expansion");
  EXPECT_EQ(key_of("two_slab", {"heating.sink_slab_from=0.25"}), "heating.sink_slab_from");  // overlaps the source
  EXPECT_EQ(key_of("two_slab", {"heating.source_slab_to=0.2"}), "heating.source_slab_to");
  EXPECT_EQ(key_of("hot_layer_relaxation", {"heating.hot_slab_to=0.3"}), "heating.hot_slab_to");
  EXPECT_EQ(key_of("thermal_expansion_cycling", {"thermal.ambient_coefficient=0"}), "heating.ambient_cycle_amplitude");
  EXPECT_EQ(key_of("thermal_expansion_cycling", {"heating.ambient_cycle_period=0"}), "heating.ambient_cycle_period");
  EXPECT_EQ(key_of("hot_layer_relaxation", {"loading.strain=1"}), "loading.strain");  // static run
  EXPECT_EQ(key_of("shear_heating", {"loading.duration=1"}), "loading.duration");     // shear run
}

// ------------------------------------------------------------ shear heating

// SI fault gouge (sigma_yy 10 MPa, E 10 GPa, d 1 mm): between the first and
// the last row, external_work - heat_generated - change of (kinetic +
// elastic energy) is under 0.2 % of the external work (0.04 % measured;
// without the viscous tangential dissipation, damping 0.3 gives 0.7 %); the
// grains' heat content sum m_i c_p (T_i - T_0) equals heat_generated
// (time_scale 1; the preparation adds no heat) to rounding. With and without
// the tangential damping: the contact laws run a different loop for each
// (src/forces/contact_laws_body.hpp), whose dissipation must close the
// budget alike.
class ShearHeatingBudget : public ::testing::TestWithParam<double> {};

TEST_P(ShearHeatingBudget, ClosesTheEnergyBudgetAndHeatsTheGrains) {
  const double damping = GetParam();
  const Output out =
      run_scenario("shear_heating",
                   kQuick + std::vector<std::string>{"grains.count=300", "loading.strain=0.2",
                                                     "output.every_strain=0.02", "output.snapshot_every_strain=0.2",
                                                     "material.tangential_damping=" + std::to_string(damping)},
                   damping > 0 ? "shear_heating_damped" : "shear_heating");
  ASSERT_EQ(out.config.material.tangential_damping, damping);
  ASSERT_EQ(out.config.thermal.time_scale, 1.0);
  const auto W = out.series("external_work"), Q = out.series("heat_generated");
  const auto K = out.series("kinetic_energy"), U = out.series("elastic_energy");
  ASSERT_GE(W.size(), 5u);
  const std::size_t last = W.size() - 1;
  const double dW = W[last] - W[0], dQ = Q[last] - Q[0], dE = K[last] + U[last] - K[0] - U[0];
  EXPECT_GT(dW, 0.0);
  EXPECT_GT(dQ, 0.5 * dW);  // steady shear: most of the work is dissipated
  const double closure = (dW - dQ - dE) / dW;
  EXPECT_LT(std::abs(closure), 0.002) << "dW " << dW << " dQ " << dQ << " dE " << dE;
  RecordProperty("energy_budget_closure", std::to_string(closure));
  std::cout << "[ shear heating ] dW " << dW << " J, dQ " << dQ << " J, d(K+U) " << dE << " J, closure " << closure
            << "\n";

  // Heat content at the last snapshot (written at the last step, with the last row).
  const auto snaps = out.snapshots();
  ASSERT_FALSE(snaps.empty());
  const Snapshot s = out.snapshot(snaps.back());
  double heat = 0;
  for (std::size_t i = 0; i < s.diameter.size(); ++i)
    heat += grain_mass(out.config, s.diameter[i]) * out.config.material.heat_capacity *
            (s.temperature[i] - out.config.thermal.initial_temperature);
  EXPECT_NEAR(heat, Q[last], 1e-9 * Q[last]) << "sum m c_p (T - T0) vs heat_generated";
  const auto T = out.series("mean_temperature");
  EXPECT_GT(T[last], T[0]);
  std::cout << "[ shear heating ] heat content " << heat << " J vs heat_generated " << Q[last] << " J (rel "
            << (heat - Q[last]) / Q[last] << "), mean T " << T[0] << " -> " << T[last] << " K\n";
}
INSTANTIATE_TEST_SUITE_P(TangentialDamping, ShearHeatingBudget, ::testing::Values(0.0, 0.3));

// thermal.time_scale multiplies every heat capacity: with time_scale = 4 the
// grains' physical heat content sum m_i c_p (T_i - T_0) is heat_generated / 4
// (sum C_i (T_i - T_0) with C_i = 4 m_i c_p is heat_generated).
TEST(Scenarios, ShearHeatingTimeScaleDividesTheTemperatureRise) {
  const Output out =
      run_scenario("shear_heating",
                   kQuick + std::vector<std::string>{"grains.count=300", "loading.strain=0.05", "thermal.time_scale=4",
                                                     "output.every_strain=0.05", "output.snapshot_every_strain=0.05"},
                   "shear_heating_scaled");
  const double q = out.series("heat_generated").back();
  const Snapshot s = out.snapshot(out.snapshots().back());
  double heat = 0;
  for (std::size_t i = 0; i < s.diameter.size(); ++i)
    heat += grain_mass(out.config, s.diameter[i]) * out.config.material.heat_capacity *
            (s.temperature[i] - out.config.thermal.initial_temperature);
  EXPECT_GT(q, 0.0);
  EXPECT_NEAR(heat, q / 4, 1e-9 * q);
}

// --------------------------------------------- static packing: hot layer, two slabs

// The hot-layer and two-slab configs build the same static packing (same
// grains, seed, cell, loading); these overrides shrink both alike.
const std::vector<std::string> kStaticPacking = kQuick + std::vector<std::string>{"grains.count=800"};

// k_direct of that packing, measured once in tensor mode (a separate run: the
// profile is of field 0, which in tensor mode carries a gradient along x).
struct PackingConductivity {
  double k_direct_yy = 0, k_sum_yy = 0;
  double first_Ly = 0;  // at the first row (step 3 with output.every_time = 1)
};
const PackingConductivity& static_packing_conductivity() {
  static const PackingConductivity k = [] {
    const Output out =
        run_scenario("two_slab",
                     kStaticPacking + std::vector<std::string>{"heating.slab_power=0", "thermal.measure_tensor=true",
                                                               "loading.duration=3", "output.every_time=1",
                                                               "output.snapshot_every_time=0", "output.profile_bins=0"},
                     "k_direct");
    return PackingConductivity{mean(out.series("k_direct", 1, 1)), mean(out.series("k_sum", 1, 1)),
                               out.series("Ly").front()};
  }();
  return k;
}

// Magnitude of the first Fourier mode along y of a binned profile.
double first_mode(const double* profile, std::size_t bins) {
  std::complex<double> a = 0;
  for (std::size_t b = 0; b < bins; ++b) {
    const double y = (static_cast<double>(b) + 0.5) / static_cast<double>(bins);
    a += profile[b] * std::exp(std::complex<double>(0, -2 * std::numbers::pi * y));
  }
  return 2.0 * std::abs(a) / static_cast<double>(bins);
}

// A hot layer (y/Ly in [0.4, 0.6) at T = 1) relaxing in the static packing:
// the first Fourier mode of the profile (mean over the conducting grains)
// decays as exp(-lambda t) with lambda = k_direct_yy q^2 / c_v, q = 2 pi / Ly,
// c_v the heat capacity per volume. Which grains' capacity counts is
// ambiguous by the zero-contact fraction (~5 %): grains that never touch
// hold none of the spreading heat, those that touch now and then some. The
// rate fitted on log(amplitude) after t = 3 must lie in the band from c_v of
// all grains (slowest) to c_v of the grains with contacts in the last
// snapshot (fastest), widened by 5 % either side.
TEST(Scenarios, HotLayerFirstModeDecaysAtTheDiffusionRate) {
  const PackingConductivity& k = static_packing_conductivity();
  const Output out =
      run_scenario("hot_layer_relaxation",
                   kStaticPacking + std::vector<std::string>{"loading.duration=40", "output.every_time=1",
                                                             "output.snapshot_every_time=20", "output.profile_bins=20"},
                   "hot_layer");
  const auto time = out.series("time"), Ly = out.series("Ly"), V = out.series("volume");
  // The same packing: same cell height at the same step.
  EXPECT_NEAR(Ly.front(), k.first_Ly, 1e-9 * k.first_Ly) << "same packing as the k_direct run";
  const auto profile = out.series("temperature_profile");
  const std::size_t bins = 20, rows = time.size();
  ASSERT_EQ(profile.size(), rows * bins);
  std::vector<double> t, log_a;
  for (std::size_t r = 0; r < rows; ++r) {
    if (time[r] < 3.0) continue;
    t.push_back(time[r]);
    log_a.push_back(std::log(first_mode(&profile[r * bins], bins)));
  }
  const double measured = -slope(t, log_a);
  // c_v from the last snapshot: all grains, and those with contacts.
  const Snapshot s = out.snapshot(out.snapshots().back());
  const std::vector<int> z = s.contacts_per_grain();
  double c_all = 0, c_conducting = 0;
  for (std::size_t i = 0; i < s.diameter.size(); ++i) {
    const double c = grain_mass(out.config, s.diameter[i]) * out.config.material.heat_capacity;
    c_all += c;
    if (z[i] > 0) c_conducting += c;
  }
  const double q = 2 * std::numbers::pi / Ly.back();
  const double predicted = k.k_direct_yy * q * q / (c_conducting / V.back());
  const double predicted_all = k.k_direct_yy * q * q / (c_all / V.back());  // < predicted
  std::cout << "[ hot layer ] decay rate " << measured << ", k_direct_yy q^2 / c_v " << predicted
            << " (conducting grains; all grains " << predicted_all << "), k_direct_yy " << k.k_direct_yy
            << ", mode amplitude " << std::exp(log_a.front()) << " -> " << std::exp(log_a.back()) << "\n";
  EXPECT_GT(measured, 0.95 * predicted_all);
  EXPECT_LT(measured, 1.05 * predicted);
  EXPECT_LT(std::exp(log_a.back() - log_a.front()), 0.6) << "the layer spread";
}

// Two-slab: power P in at y/Ly in [0.2, 0.3), out at [0.7, 0.8); in the steady
// state each gap carries its share through Lx Lz, k = P / (Lx Lz (|dT/dy|_1 +
// |dT/dy|_2)) (= (P/2) / (Lx Lz |dT/dy|) for an even split). Within 6 % of
// k_direct_yy of the same static packing, and below k_sum_yy.
TEST(Scenarios, TwoSlabConductivityMatchesKDirect) {
  const PackingConductivity& k = static_packing_conductivity();
  const Output out =
      run_scenario("two_slab",
                   kStaticPacking + std::vector<std::string>{"loading.duration=300", "output.every_time=1",
                                                             "output.snapshot_every_time=0", "output.profile_bins=24"},
                   "two_slab");
  const auto time = out.series("time"), Ly = out.series("Ly"), Lx = out.series("Lx"), Lz = out.series("Lz");
  EXPECT_NEAR(Ly.front(), k.first_Ly, 1e-9 * k.first_Ly) << "same packing as the k_direct run";
  const auto profile = out.series("temperature_profile");
  const std::size_t bins = 24, rows = time.size();
  ASSERT_EQ(profile.size(), rows * bins);
  // Steady window: the last quarter of the run.
  std::vector<double> steady(bins, 0.0);
  std::size_t used = 0;
  for (std::size_t r = 0; r < rows; ++r) {
    if (time[r] < 0.75 * time.back()) continue;
    for (std::size_t b = 0; b < bins; ++b) steady[b] += profile[r * bins + b];
    ++used;
  }
  for (double& v : steady) v /= static_cast<double>(used);
  const HeatingConfig& h = out.config.heating;
  const double ly = Ly.back(), margin = out.config.grains.diameter;
  // Gap 1: source top to sink bottom; gap 2: sink top to the source bottom + Ly.
  auto gap_slope = [&](double lo, double hi, bool wrap) {
    std::vector<double> y, temp;
    for (std::size_t b = 0; b < bins; ++b) {
      double yb = (static_cast<double>(b) + 0.5) / static_cast<double>(bins) * ly;
      if (wrap && yb < h.source_slab_from * ly) yb += ly;
      if (yb >= lo + margin && yb <= hi - margin) {
        y.push_back(yb);
        temp.push_back(steady[b]);
      }
    }
    EXPECT_GE(y.size(), 3u);
    return slope(y, temp);
  };
  const double s1 = gap_slope(h.source_slab_to * ly, h.sink_slab_from * ly, false);
  const double s2 = gap_slope(h.sink_slab_to * ly, (1 + h.source_slab_from) * ly, true);
  EXPECT_LT(s1, 0.0);  // downhill from the source to the sink
  EXPECT_GT(s2, 0.0);
  const double area = Lx.back() * Lz.back();
  const double k_two_slab = h.slab_power / (area * (std::abs(s1) + std::abs(s2)));
  const double split = std::abs(s1) / (std::abs(s1) + std::abs(s2));
  const double k_sum = mean(out.series("k_sum", 1, 1));
  std::cout << "[ two slab ] k_two_slab " << k_two_slab << " (share through gap 1 " << split << "), k_direct_yy "
            << k.k_direct_yy << ", k_sum_yy " << k_sum << "\n";
  EXPECT_NEAR(k_two_slab / k.k_direct_yy, 1.0, 0.06);
  EXPECT_LT(k_two_slab, k_sum);
  EXPECT_NEAR(split, 0.5, 0.1);
  // No net power: the mean temperature stays at the initial one.
  const auto T = out.series("mean_temperature");
  EXPECT_NEAR(T.back(), out.config.thermal.initial_temperature, 0.02 * h.slab_power / (area * k.k_direct_yy));
}

// ---------------------------------------------------------- ambient cooling

// The sample starts the run at thermal.initial_temperature (no exchange during
// the preparation) and its mean temperature follows T_amb + (T_0 - T_amb)
// exp(-lambda t), lambda = sum h_i / sum C_i: within 1 % of (T_0 - T_amb) at
// every row, fitted log-slope within 2 % of lambda. The Biot-like number
// h pi d_i^2 / sum_c H_c of the conducting grains is small (median < 0.1).
TEST(Scenarios, AmbientCoolingFollowsTheLumpedExponential) {
  const Output out =
      run_scenario("ambient_cooling",
                   kQuick + std::vector<std::string>{"grains.count=300", "loading.duration=60", "output.every_time=1",
                                                     "output.snapshot_every_time=30"},
                   "ambient_cooling");
  const ThermalConfig& th = out.config.thermal;
  const Snapshot s = out.snapshot(out.snapshots().front());
  double h_sum = 0, c_sum = 0;
  for (double d : s.diameter) {
    h_sum += th.ambient_coefficient * std::numbers::pi * d * d;
    c_sum += grain_mass(out.config, d) * out.config.material.heat_capacity * th.time_scale;
  }
  const double lambda = h_sum / c_sum;
  const auto time = out.series("time"), T = out.series("mean_temperature");
  const double span = th.initial_temperature - th.ambient_temperature;
  double worst = 0;
  std::vector<double> log_t;
  for (std::size_t r = 0; r < time.size(); ++r) {
    const double predicted = th.ambient_temperature + span * std::exp(-lambda * time[r]);
    worst = std::max(worst, std::abs(T[r] - predicted) / span);
    log_t.push_back(std::log((T[r] - th.ambient_temperature) / span));
  }
  const double fitted = -slope(time, log_t);
  // Biot-like number of the conducting grains.
  std::vector<double> conductance(s.diameter.size(), 0.0), biot;
  for (std::size_t c = 0; c < s.contact_radius.size(); ++c)
    for (int e = 0; e < 2; ++e)
      conductance[static_cast<std::size_t>(s.pairs[2 * c + e])] +=
          2 * s.contact_radius[c] * out.config.material.conductivity;
  for (std::size_t i = 0; i < s.diameter.size(); ++i)
    if (conductance[i] > 0)
      biot.push_back(th.ambient_coefficient * std::numbers::pi * s.diameter[i] * s.diameter[i] / conductance[i]);
  std::nth_element(biot.begin(), biot.begin() + static_cast<long>(biot.size() / 2), biot.end());
  const double median_biot = biot[biot.size() / 2];
  std::cout << "[ ambient cooling ] lambda = sum h / sum C " << lambda << ", fitted " << fitted << " (ratio "
            << fitted / lambda << "), worst |T - exp| / (T0 - Tamb) " << worst << ", median Bi " << median_biot << "\n";
  EXPECT_LT(worst, 0.01);
  EXPECT_NEAR(fitted / lambda, 1.0, 0.02);
  EXPECT_LT(median_biot, 0.1);
  EXPECT_GT(T.front(), th.ambient_temperature + 0.9 * span) << "the cooling starts with the run";
}

// ------------------------------------------------ thermal expansion cycling

// Two ambient cycles at constant sigma_yy: every snapshot's diameters follow
// the grains' temperatures exactly, d_i / d0_i - 1 = alpha (T_i - T_0) (d0_i of
// the seeded sample, rebuilt here); sigma_yy stays at the target (run mean
// within 1 %, every row within 6 %); the solid fraction at the reference
// diameters, sum pi d0^3 / 6 / V, is higher after the first cycle than at
// the start by > 1e-4 and stays so (compaction; the later cycles' ratchet,
// ~1e-5 per cycle, is below the noise of 300 grains).
TEST(Scenarios, ThermalExpansionFollowsTemperatureAndCompacts) {
  const Output out =
      run_scenario("thermal_expansion_cycling",
                   kQuick + std::vector<std::string>{"grains.count=300", "loading.duration=2400",
                                                     "heating.ambient_cycle_period=1200", "output.every_time=20",
                                                     "output.snapshot_every_time=1200"},
                   "cycling");
  LeesEdwardsCell cell;
  const Particles initial = make_loose_packing(out.config, cell);
  const double alpha = out.config.material.thermal_expansion, t0 = out.config.thermal.initial_temperature;
  const auto snaps = out.snapshots();
  ASSERT_GE(snaps.size(), 2u);
  std::vector<double> nu_ref, cycle_time;
  for (const std::string& name : snaps) {
    const Snapshot s = out.snapshot(name);
    ASSERT_EQ(s.diameter.size(), initial.size());
    double worst = 0, solid0 = 0, spread = 0;
    for (std::size_t i = 0; i < s.diameter.size(); ++i) {
      const double d0 = initial.diameter[i];
      worst = std::max(worst, std::abs(s.diameter[i] / d0 - 1 - alpha * (s.temperature[i] - t0)));
      spread = std::max(spread, std::abs(s.diameter[i] / d0 - 1));
      solid0 += std::numbers::pi * d0 * d0 * d0 / 6;
    }
    EXPECT_LT(worst, 1e-12) << name;
    EXPECT_GT(spread, 1e-3 * alpha * out.config.heating.ambient_cycle_amplitude) << name << ": sizes changed";
    nu_ref.push_back(solid0 / s.volume());
    cycle_time.push_back(s.time);
  }
  const auto syy = out.series("sigma", 1, 1);
  const double target = derive_parameters(out.config).normal_stress;
  double worst_syy = 0;
  for (double v : syy) worst_syy = std::max(worst_syy, std::abs(v / target - 1));
  EXPECT_NEAR(mean(syy) / target, 1.0, 0.01);
  EXPECT_LT(worst_syy, 0.06);
  // Compaction: the reference solid fraction at the start (first row, its
  // near-uniform temperature's expansion taken out: sum d^3 = (1 + alpha dT)^3
  // sum d0^3) and at the end of each cycle.
  const auto nu = out.series("nu"), T = out.series("mean_temperature");
  const double nu_start = nu.front() / std::pow(1 + alpha * (T.front() - t0), 3);
  std::ostringstream cycles;
  cycles << "reference nu at the start " << nu_start;
  for (std::size_t c = 0; c < nu_ref.size(); ++c) cycles << ", after t = " << cycle_time[c] << ": " << nu_ref[c];
  std::cout << "[ thermal cycling ] sigma_yy / target mean " << mean(syy) / target << ", worst row " << worst_syy
            << "; " << cycles.str() << "\n";
  EXPECT_GT(nu_ref.front(), nu_start + 1e-4) << cycles.str();  // the first cycle compacts
  EXPECT_GT(nu_ref.back(), nu_start + 1e-4) << cycles.str();   // and the later ones do not undo it
}

// The list follows growing grains: a loose sample whose grains all grow by 30
// % in one step (beyond the skin) gets its list rebuilt with a larger cutoff,
// and the contact pass then finds every overlapping pair (brute force over
// all pairs); masses are kept and the inertia follows m d^2 / 10.
TEST(Scenarios, ThermalExpansionRebuildsTheNeighbourList) {
  Config config = load_config(scenario_path("thermal_expansion_cycling"),
                              {"grains.count=200", "numerics.skin=0.05", "material.thermal_expansion=0.3",
                               "heating.ambient_cycle_amplitude=0", "thermal.ambient_coefficient=0"});
  Simulation sim(config);
  const std::vector<Real> mass = sim.particles().mass, d0 = sim.particles().diameter;
  const Real cutoff = sim.neighbors().cutoff();
  for (Real& theta : sim.thermal().theta) theta = config.thermal.initial_temperature + 1.0;
  sim.step();  // the thermal advance at its end grows the grains
  const Measurement m = sim.step_and_measure();
  const Particles& p = sim.particles();
  EXPECT_GT(sim.neighbors().cutoff(), cutoff);  // rebuilt for the larger grains
  EXPECT_GE(sim.neighbors().cutoff(), p.max_diameter());
  long overlapping = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    EXPECT_NEAR(p.diameter[i], d0[i] * 1.3, 1e-12);
    EXPECT_EQ(p.mass[i], mass[i]);
    EXPECT_NEAR(p.inertia[i], 0.1 * mass[i] * p.diameter[i] * p.diameter[i], 1e-12 * p.inertia[i]);
    for (std::size_t j = i + 1; j < p.size(); ++j)
      if (sim.cell().nearest_image(p.position[i], p.position[j]).branch.norm() < 0.5 * (p.diameter[i] + p.diameter[j]))
        ++overlapping;
  }
  EXPECT_GT(overlapping, 100);
  EXPECT_EQ(static_cast<long>(m.contacts), overlapping);
}

// ---------------------------------------------------------- gradient shear

// Under shear with the three gradients imposed: k_direct along each axis is
// positive and below k_sum (minimum dissipation; conductive part, 2 %
// allowance for the unsteadiness), mean k_direct_yy / k_sum_yy in (0.7, 1).
TEST(Scenarios, GradientShearKDirectBelowKSum) {
  const Output out =
      run_scenario("gradient_shear",
                   kQuick + std::vector<std::string>{"grains.count=300", "loading.strain=0.2",
                                                     "output.every_strain=0.02", "output.snapshot_every_strain=0"},
                   "gradient_shear");
  std::vector<double> ratio;
  const auto k_direct_yy = out.series("k_direct", 1, 1);
  for (int a = 0; a < 3; ++a) {
    const auto kd = out.series("k_direct_cond", a, a), ks = out.series("k_sum", a, a);
    ASSERT_FALSE(kd.empty());
    for (std::size_t r = 0; r < kd.size(); ++r) {
      EXPECT_GT(kd[r], 0.0);
      EXPECT_LT(kd[r], 1.02 * ks[r]) << "axis " << a << " row " << r;
      if (a == 1) ratio.push_back(k_direct_yy[r] / ks[r]);
    }
  }
  std::cout << "[ gradient shear ] mean k_direct_yy / k_sum_yy " << mean(ratio) << "\n";
  EXPECT_GT(mean(ratio), 0.7);
  EXPECT_LT(mean(ratio), 1.0);
}

}  // namespace
}  // namespace granheat
