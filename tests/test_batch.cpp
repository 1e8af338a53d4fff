// Sweeps and batch execution: sweep parsing (product / zip, names, bad
// input), steady-state statistics with autocorrelation, and a small batch
// with a failing run, resume and shards.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <set>
#include <sstream>

#include "cli_support.hpp"
#include "granheat/app/batch.hpp"
#include "granheat/core/error.hpp"
#include "granheat/io/hdf5_file.hpp"
#include "granheat/measure/steady_state.hpp"
#include "granheat/scenario/sweep.hpp"

namespace granheat {
namespace {

namespace fs = std::filesystem;

fs::path scratch_dir(const std::string& name) { return cli_test::fresh_scratch_dir("batch", name); }

fs::path write_file(const fs::path& p, const std::string& text) {
  std::ofstream(p) << text;
  return p;
}

const std::string kBase = std::string("base = \"") + GRANHEAT_SOURCE_DIR + "/configs/default.toml\"\n";

TEST(SteadyStatistics, UncorrelatedSamplesGiveTheClassicalStandardError) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> normal(2.0, 0.5);
  std::vector<double> x(20000);
  for (double& v : x) v = normal(rng);
  const SteadyStatistics s = steady_statistics(x);
  EXPECT_NEAR(s.mean, 2.0, 5 * 0.5 / std::sqrt(20000.0));
  EXPECT_NEAR(s.std, 0.5, 0.01);
  EXPECT_NEAR(s.tau_int, 0.5, 0.1);
  EXPECT_NEAR(s.stderr_mean, 0.5 / std::sqrt(20000.0), 0.2 * 0.5 / std::sqrt(20000.0));
}

TEST(SteadyStatistics, AutoregressiveSeriesHasItsAnalyticalCorrelationTime) {
  // AR(1) x_t = phi x_{t-1} + e_t: tau_int = (1 + phi) / (2 (1 - phi)).
  const double phi = 0.9;
  std::mt19937_64 rng(11);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::vector<double> x(200000);
  double v = 0;
  for (double& xi : x) xi = v = phi * v + normal(rng);
  const SteadyStatistics s = steady_statistics(x);
  const double tau = (1 + phi) / (2 * (1 - phi));
  EXPECT_NEAR(s.tau_int, tau, 0.15 * tau);
  // The naive error underestimates by sqrt(2 tau).
  const double naive = s.std / std::sqrt(static_cast<double>(x.size()));
  EXPECT_NEAR(s.stderr_mean / naive, std::sqrt(2 * tau), 0.1 * std::sqrt(2 * tau));
}

TEST(SteadyStatistics, DegenerateSeries) {
  const std::vector<double> constant(10, 3.0);
  const SteadyStatistics c = steady_statistics(constant);
  EXPECT_EQ(c.mean, 3.0);
  EXPECT_EQ(c.stderr_mean, 0.0);
  EXPECT_TRUE(std::isnan(steady_statistics(std::vector<double>{}).mean));
  EXPECT_TRUE(std::isnan(steady_statistics(std::vector<double>{1.0}).stderr_mean));
}

// The rate of a cumulative quantity: first to last sample over the time
// between, the standard error from the per-interval rates.
TEST(SteadyRate, IsTheSlopeFromTheFirstToTheLastSample) {
  const std::vector<double> t = {1.0, 2.0, 3.0, 4.0, 5.0};
  const std::vector<double> x = {10.0, 12.0, 15.0, 16.0, 18.0};  // per-interval rates 2, 3, 1, 2
  const SteadyStatistics r = steady_rate(t, x);
  EXPECT_EQ(r.samples, 5u);
  EXPECT_EQ(r.mean, 2.0);
  EXPECT_EQ(r.stderr_mean, steady_statistics(std::vector<double>{2.0, 3.0, 1.0, 2.0}).stderr_mean);
  EXPECT_GT(r.stderr_mean, 0.0);
  EXPECT_TRUE(std::isnan(steady_rate(std::vector<double>{1.0}, std::vector<double>{2.0}).mean));
  EXPECT_TRUE(std::isnan(steady_rate(std::vector<double>{}, std::vector<double>{}).mean));
}

// An output heated at a constant rate (heat_generated = 0.5 t, work 0.75 t
// plus a start-up offset): the summary has the two rates, with no
// uncertainty, and no means of the totals.
TEST(SteadyRate, SummaryReportsTheRateOfTheCumulativeColumns) {
  const fs::path path = scratch_dir("rate") / "constant_rate.h5";
  std::vector<double> time, strain, heat, work, z;
  for (int k = 0; k < 20; ++k) {
    time.push_back(0.125 * k);
    strain.push_back(0.05 * k);
    heat.push_back(0.5 * time.back());
    work.push_back(3.0 + 0.75 * time.back());
    z.push_back(4.0 + (k % 2));
  }
  {
    io::Hdf5File f = io::Hdf5File::create(path.string());
    const std::vector<std::uint64_t> rows = {time.size()};
    f.write_dataset("/timeseries/time", time, rows);
    f.write_dataset("/timeseries/strain", strain, rows);
    f.write_dataset("/timeseries/heat_generated", heat, rows);
    f.write_dataset("/timeseries/external_work", work, rows);
    f.write_dataset("/timeseries/Z", z, rows);
  }
  const RunSteadyStatistics s = steady_run_statistics(io::Hdf5File::open_read(path.string()), 0.5);
  EXPECT_EQ(s.samples, 10u);
  std::map<std::string, SteadyStatistics> by_name(s.quantities.begin(), s.quantities.end());
  EXPECT_FALSE(by_name.contains("heat_generated"));
  EXPECT_FALSE(by_name.contains("external_work"));
  ASSERT_TRUE(by_name.contains("heat_generated_rate"));
  ASSERT_TRUE(by_name.contains("external_work_rate"));
  EXPECT_DOUBLE_EQ(by_name["heat_generated_rate"].mean, 0.5);
  EXPECT_DOUBLE_EQ(by_name["external_work_rate"].mean, 0.75);
  EXPECT_NEAR(by_name["heat_generated_rate"].stderr_mean, 0.0, 1e-12);
  EXPECT_EQ(by_name["heat_generated_rate"].samples, 10u);
  EXPECT_EQ(by_name["Z"].mean, 4.5);
}

TEST(Sweep, ProductAndZipModes) {
  const fs::path dir = scratch_dir("modes");
  const std::string sweep = kBase + R"(output_dir = "out"
[set]
"grains.count" = 300
[sweep]
"material.friction" = [0.0, 0.2, 0.4]
"loading.inertial_number" = [0.01, 0.1]
)";
  const Sweep p = parse_sweep(sweep, (dir / "s.toml").string());
  ASSERT_EQ(p.runs.size(), 6u);
  EXPECT_EQ(p.output_dir, (dir / "out").string());
  for (const SweepRun& r : p.runs) {
    EXPECT_EQ(r.config.grains.count, 300);
    EXPECT_EQ(fs::path(r.config.output.file).parent_path(), dir / "out");
  }
  // Every combination exactly once; names carry the values.
  std::set<std::pair<double, double>> seen;
  for (const SweepRun& r : p.runs) seen.emplace(r.config.material.friction, *r.config.loading.inertial_number);
  EXPECT_EQ(seen.size(), 6u);
  EXPECT_NE(p.runs[0].name.find("friction=0.0"), std::string::npos) << p.runs[0].name;
  EXPECT_NE(p.runs[5].name.find("friction=0.4"), std::string::npos) << p.runs[5].name;

  const Sweep z = parse_sweep(kBase + R"(output_dir = "out"
mode = "zip"
[sweep]
"material.friction" = [0.0, 0.2, 0.4]
"loading.inertial_number" = [0.01, 0.03, 0.1]
)",
                              (dir / "z.toml").string());
  ASSERT_EQ(z.runs.size(), 3u);
  EXPECT_DOUBLE_EQ(z.runs[1].config.material.friction, 0.2);
  EXPECT_DOUBLE_EQ(*z.runs[1].config.loading.inertial_number, 0.03);
}

TEST(Sweep, BadSweepsNameTheProblem) {
  const fs::path dir = scratch_dir("bad");
  const std::string path = (dir / "s.toml").string();
  struct Case {
    std::string text, key, fragment;
  };
  const std::vector<Case> cases = {
      {"output_dir = \"o\"\n[sweep]\n\"material.friction\" = [0.1]\n", "base", "missing"},
      {kBase + "[sweep]\n\"material.friction\" = [0.1]\n", "output_dir", "missing"},
      {kBase + "output_dir = \"o\"\n", "sweep", "missing"},
      {kBase + "output_dir = \"o\"\n[sweep]\n\"material.frction\" = [0.1]\n", "sweep.material.frction",
       "not a config key"},
      {kBase + "output_dir = \"o\"\n[sweep]\n\"material.friction\" = []\n", "sweep.material.friction", "non-empty"},
      {kBase + "output_dir = \"o\"\n[sweep]\n\"material.friction\" = 0.1\n", "sweep.material.friction", "list"},
      {kBase + "output_dir = \"o\"\nmode = \"zip\"\n[sweep]\n\"material.friction\" = [0.1, 0.2]\n"
               "\"loading.kappa\" = [1e-3]\n",
       "sweep.material.friction", "equal length"},
      {kBase + "output_dir = \"o\"\nmode = \"cartesian\"\n[sweep]\n\"material.friction\" = [0.1]\n", "mode", "product"},
      {kBase + "output_dir = \"o\"\nsteady_from_strain = -1\n[sweep]\n\"material.friction\" = [0.1]\n",
       "steady_from_strain", ">= 0"},
      {kBase + "output_dir = \"o\"\njobs = 3\n[sweep]\n\"material.friction\" = [0.1]\n", "jobs", "unknown"},
      // A value the config rejects names the run and the key.
      {kBase + "output_dir = \"o\"\n[sweep]\n\"material.friction\" = [0.1, -1.0]\n", "material.friction",
       "in sweep run 001"},
      {"base = \"/nonexistent/base.toml\"\noutput_dir = \"o\"\n[sweep]\n\"material.friction\" = [0.1]\n", "base",
       "cannot read"},
      {kBase + "output_dir = \"o\"\n[sweep\n", "sweep", ":"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.text);
    try {
      parse_sweep(c.text, path);
      ADD_FAILURE() << "accepted";
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.key, c.key) << e.what();
      EXPECT_NE(std::string(e.what()).find(c.fragment), std::string::npos) << e.what();
    }
  }
  EXPECT_THROW(load_sweep((dir / "missing.toml").string()), ConfigError);
  EXPECT_THROW(parse_shard("2/2"), ConfigError);
  EXPECT_THROW(parse_shard("x"), ConfigError);
  EXPECT_THROW(parse_shard("1/0"), ConfigError);
  EXPECT_EQ(parse_shard("3/16"), std::make_pair(3, 16));
}

// Issue 30, defect 10: sscanf("%d") wrapped 4294967296/4294967297 to 0/1.
TEST(Sweep, ShardNumbersAreCheckedForOverflowAndForm) {
  for (const std::string bad :
       {"4294967296/4294967297", "2147483648/2147483649", "0/4294967297", "99999999999999999999/1", "-1/2", "+1/2",
        " 1/2", "1/2 ", "1/", "/2", "1/2/3", "0x1/2", "1.5/2", "1/2x", "", "/"}) {
    SCOPED_TRACE(bad);
    try {
      parse_shard(bad);
      ADD_FAILURE() << "accepted";
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.key, "--shard");
      EXPECT_NE(std::string(e.what()).find("'" + bad + "'"), std::string::npos) << e.what();
    }
  }
  try {
    parse_shard("4294967296/4294967297");
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("out of range"), std::string::npos) << e.what();
  }
  EXPECT_EQ(parse_shard("2147483646/2147483647"), std::make_pair(2147483646, 2147483647));
  EXPECT_EQ(parse_shard("0/1"), std::make_pair(0, 1));
}

TEST(Batch, RunsResumesShardsAndReportsFailures) {
  const fs::path dir = scratch_dir("run");
  // A wrapper that fails one run the way a crashing run would, so the
  // batch's failure handling is exercised without a real crash.
  const fs::path wrapper = write_file(dir / "wrapper.sh", std::string("#!/bin/sh\n"
                                                                      "case \"$*\" in *friction=0.3*) echo 'granheat: "
                                                                      "numerical error: boom' >&2; exit 2;; esac\n"
                                                                      "exec ") +
                                                              GRANHEAT_BINARY + " \"$@\"\n");
  fs::permissions(wrapper, fs::perms::owner_all);
  const fs::path sweep_file = write_file(dir / "sweep.toml", kBase + R"(output_dir = "out"
steady_from_strain = 0.1
[set]
"grains.count" = 120
"loading.strain" = 0.3
"output.every_strain" = 0.02
"output.snapshot_every_strain" = 0.0
"preparation.relax_time" = 50.0
[sweep]
"material.friction" = [0.1, 0.3, 0.5]
)");
  const Sweep sweep = load_sweep(sweep_file.string());
  BatchOptions options;
  options.jobs = 2;
  options.executable = wrapper.string();
  std::ostringstream log;
  const BatchReport first = run_batch(sweep, options, log);
  EXPECT_EQ(first.complete, 2) << log.str();
  EXPECT_EQ(first.failed, 1) << log.str();
  ASSERT_EQ(first.failures.size(), 1u);
  EXPECT_NE(first.failures[0].first.find("friction=0.3"), std::string::npos);
  EXPECT_NE(first.failures[0].second.find("boom"), std::string::npos) << first.failures[0].second;
  EXPECT_EQ(run_status(sweep.runs[0].config.output.file), "complete");

  // Rerunning without --resume refuses to overwrite.
  EXPECT_THROW(run_batch(sweep, options, log), ConfigError);
  // --resume skips the complete runs and retries the failed one.
  options.resume = true;
  options.executable = GRANHEAT_BINARY;
  const BatchReport second = run_batch(sweep, options, log);
  EXPECT_EQ(second.skipped, 2);
  EXPECT_EQ(second.complete, 1);
  EXPECT_EQ(second.failed, 0);

  write_batch_summary(sweep, log);
  std::ifstream csv(dir / "out" / "summary.csv");
  std::string header, line;
  std::getline(csv, header);
  EXPECT_NE(header.find("material.friction"), std::string::npos);
  EXPECT_NE(header.find("k_sum_yy_mean"), std::string::npos);
  EXPECT_NE(header.find("k_direct1_stderr"), std::string::npos);
  EXPECT_NE(header.find(",external_work_rate_mean,external_work_rate_stderr"), std::string::npos) << header;
  EXPECT_NE(header.find(",heat_generated_rate_mean,"), std::string::npos) << header;
  EXPECT_EQ(header.find(",external_work_mean"), std::string::npos) << header;
  EXPECT_EQ(header.find(",heat_generated_mean"), std::string::npos) << header;
  int lines = 0;
  while (std::getline(csv, line)) {
    ++lines;
    EXPECT_NE(line.find(",complete,"), std::string::npos) << line;
  }
  EXPECT_EQ(lines, 3);
  const io::Hdf5File h5 = io::Hdf5File::open_read((dir / "out" / "summary.h5").string());
  const auto friction = h5.read_double("/parameters/material.friction");
  EXPECT_EQ(friction, (std::vector<double>{0.1, 0.3, 0.5}));
  const auto z = h5.read_double("/mean/Z");
  const auto z_err = h5.read_double("/stderr/Z");
  ASSERT_EQ(z.size(), 3u);
  for (std::size_t r = 0; r < 3; ++r) {
    EXPECT_GT(z[r], 2.0);
    EXPECT_LT(z[r], 8.0);
    EXPECT_GT(z_err[r], 0.0);
  }
  // The summary means are the plain means of the steady rows of each output.
  const io::Hdf5File run0 = io::Hdf5File::open_read(sweep.runs[0].config.output.file);
  const auto strain = run0.read_double("/timeseries/strain"), zs = run0.read_double("/timeseries/Z");
  double sum = 0;
  int n = 0;
  for (std::size_t k = 0; k < strain.size(); ++k)
    if (strain[k] >= 0.1) sum += zs[k], ++n;
  EXPECT_DOUBLE_EQ(z[0], sum / n);

  // Shards split the runs: shard 1/2 owns run 1 only.
  const fs::path sharded = write_file(dir / "sharded.toml", kBase + R"(output_dir = "sharded"
[sweep]
"material.friction" = [0.1, 0.3, 0.5]
"loading.strain" = [0.0]
"grains.count" = [100]
)");
  const Sweep s2 = load_sweep(sharded.string());
  BatchOptions shard;
  shard.shard_index = 1;
  shard.shard_count = 2;
  shard.executable = GRANHEAT_BINARY;
  // strain 0 with a shear rate is fine: preparation only.
  const BatchReport r2 = run_batch(s2, shard, log);
  EXPECT_EQ(r2.complete + r2.failed, 1) << log.str();
  EXPECT_EQ(run_status(s2.runs[0].config.output.file), "missing");
  EXPECT_NE(run_status(s2.runs[1].config.output.file), "missing");
  EXPECT_EQ(run_status(s2.runs[2].config.output.file), "missing");
}

}  // namespace
}  // namespace granheat
