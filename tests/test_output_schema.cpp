// The self-describing output (issue 26): every dataset and root attribute
// of a real run carries a description and its units (io/output_schema.hpp),
// docs/output.md names every entry of the table, the snapshots' contact
// conductance and heat flow recompute from the snapshot and sum to the
// time series' q_cond, and output.compression stores the same values.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "cli_support.hpp"
#include "granheat/io/hdf5_file.hpp"
#include "granheat/io/output_schema.hpp"
#include "granheat/scenario/config.hpp"

namespace granheat {
namespace {

namespace fs = std::filesystem;
using namespace cli_test;

// A thermal tensor run with snapshots, written once per test program, plain
// and compressed.
class OutputSchemaRun : public ::testing::Test {
 protected:
  static fs::path dir() { return fs::temp_directory_path() / ("granheat_schema_" + std::to_string(::getpid())); }
  static fs::path plain() { return dir() / "plain.h5"; }
  static fs::path compressed() { return dir() / "compressed.h5"; }

  static void SetUpTestSuite() {
    fs::remove_all(dir());
    fs::create_directories(dir());
    for (const bool compress : {false, true}) {
      const fs::path out = compress ? compressed() : plain();
      const Result r = run({GRANHEAT_BINARY, "run",
                            kDefaultConfig,  "-o",
                            out.string(),    "--quiet",
                            "--set",         "grains.count=120",
                            "--set",         "loading.strain=0.2",
                            "--set",         "output.every_strain=0.02",
                            "--set",         "output.snapshot_every_strain=0.05",
                            "--set",         "output.profile_bins=4",
                            "--set",         "preparation.relax_time=50",
                            "--set",         "material.conductivity=2.5",
                            "--set",         std::string("output.compression=") + (compress ? "true" : "false")},
                           dir() / (out.stem().string() + ".log"));
      ASSERT_EQ(r.code, 0) << r.output;
    }
  }
  static void TearDownTestSuite() { fs::remove_all(dir()); }
};

bool is_group(const io::Hdf5File& f, const std::string& path) {
  try {
    (void)f.list_children(path);
    return true;
  } catch (const IoError&) {
    return false;
  }
}

// Every dataset under `group`, recursively (absolute paths).
void collect_datasets(const io::Hdf5File& f, const std::string& group, std::vector<std::string>& out) {
  for (const std::string& name : f.list_children(group)) {
    const std::string path = (group == "/" ? "" : group) + "/" + name;
    if (is_group(f, path))
      collect_datasets(f, path, out);
    else
      out.push_back(path);
  }
}

std::vector<std::string> snapshot_groups(const io::Hdf5File& f) {
  std::vector<std::string> groups;
  for (const std::string& name : f.list_children("/snapshots")) groups.push_back("/snapshots/" + name);
  return groups;
}

TEST_F(OutputSchemaRun, EveryDatasetAndRootAttributeHasDescriptionAndUnits) {
  const io::Hdf5File f = io::Hdf5File::open_read(plain().string());
  std::vector<std::string> datasets;
  collect_datasets(f, "/", datasets);
  ASSERT_GT(datasets.size(), 100u);
  const auto has = [&](const std::string& part) {
    return std::any_of(datasets.begin(), datasets.end(), [&](const std::string& d) { return d.find(part) != d.npos; });
  };
  for (const char* expected : {"/timeseries/q_cond", "/timeseries/k_direct", "/timeseries/temperature_profile",
                               "/contacts/heat_flow", "/contacts/conductance", "/contact_segments", "/temperature"})
    EXPECT_TRUE(has(expected)) << expected;
  for (const std::string& d : datasets) {
    ASSERT_TRUE(f.has_attribute(d, "description")) << d;
    ASSERT_TRUE(f.has_attribute(d, "units")) << d;
    EXPECT_FALSE(f.read_attribute_string(d, "description").empty()) << d;
    EXPECT_FALSE(f.read_attribute_string(d, "units").empty()) << d;
  }
  const std::vector<std::string> root = f.list_attributes("/");
  for (const char* expected : {"unit_system", "schema_version", "config", "status", "wall_seconds", "kappa"})
    EXPECT_NE(std::find(root.begin(), root.end(), expected), root.end()) << expected;
  for (const std::string& a : root) {
    const std::string info = "/attribute_info/" + a;
    ASSERT_TRUE(f.exists(info)) << "root attribute " << a << " has no " << info;
    EXPECT_FALSE(f.read_attribute_string(info, "description").empty()) << a;
    EXPECT_FALSE(f.read_attribute_string(info, "units").empty()) << a;
  }
  EXPECT_EQ(f.read_attribute_int("/", "schema_version"), io::kOutputSchemaVersion);
  EXPECT_NE(f.read_attribute_string("/", "unit_system").find("docs/model.md"), std::string::npos);
  EXPECT_EQ(f.read_attribute_string("/timeseries/q_cond", "units"), "heat flux density (energy / (time length^2))");
  EXPECT_EQ(f.read_attribute_string("/attribute_info/normal_stress", "units"), "stress (force / length^2)");
}

TEST(OutputSchema, DocsNameEveryEntryOfTheTable) {
  const std::string docs = read_text(std::string(GRANHEAT_SOURCE_DIR) + "/docs/output.md");
  ASSERT_FALSE(docs.empty());
  for (const io::SchemaEntry& e : io::output_schema()) {
    // A table row of docs/output.md: | `name` | shape | units | meaning |
    std::string row = "| `";
    row.append(e.name).append("` | ").append(e.shape.empty() ? "scalar" : e.shape).append(" | ").append(e.units);
    row += " | ";
    EXPECT_NE(docs.find(row), std::string::npos) << "docs/output.md has no row starting " << row;
  }
  EXPECT_NE(docs.find("now " + std::to_string(io::kOutputSchemaVersion) + "."), std::string::npos);
}

TEST(OutputSchema, TableHasNoDuplicatesAndNoEmptyFields) {
  const auto table = io::output_schema();
  for (std::size_t a = 0; a < table.size(); ++a) {
    EXPECT_FALSE(table[a].units.empty()) << table[a].name;
    EXPECT_FALSE(table[a].description.empty()) << table[a].name;
    for (std::size_t b = a + 1; b < table.size(); ++b)
      EXPECT_FALSE(table[a].place == table[b].place && table[a].name == table[b].name) << table[a].name;
  }
}

// The row of /timeseries at time t, or -1.
long row_at(const std::vector<double>& times, double t) {
  const auto it = std::find(times.begin(), times.end(), t);
  return it == times.end() ? -1 : static_cast<long>(it - times.begin());
}

TEST_F(OutputSchemaRun, SnapshotHeatFlowRecomputesAndSumsToTheConductiveFlux) {
  const io::Hdf5File f = io::Hdf5File::open_read(plain().string());
  const Config config = parse_config(f.read_attribute_string("/", "config"));
  const double ks = config.material.conductivity;
  ASSERT_EQ(ks, 2.5);
  // Tensor mode: G_f = g e_f with g = |gradient|, or 1.
  const auto& gv = config.thermal.gradient;
  const double norm = std::sqrt(gv[0] * gv[0] + gv[1] * gv[1] + gv[2] * gv[2]);
  const double g = norm > 0 ? norm : 1.0;
  const std::vector<double> times = f.read_double("/timeseries/time");
  const std::vector<double> q_cond = f.read_double("/timeseries/q_cond");  // T x 3 x 3
  const std::vector<double> volume = f.read_double("/timeseries/volume");
  long matched = 0;
  for (const std::string& s : snapshot_groups(f)) {
    std::vector<std::uint64_t> shape;
    const std::vector<double> x = f.read_double(s + "/positions");
    const std::vector<double> temperature = f.read_double(s + "/temperature");  // N x 3
    const std::vector<std::int64_t> pairs = f.read_int(s + "/contacts/pairs");
    const std::vector<double> branch = f.read_double(s + "/contacts/branch");
    const std::vector<double> a = f.read_double(s + "/contacts/contact_radius");
    const std::vector<double> h = f.read_double(s + "/contacts/conductance");
    const std::vector<double> phi = f.read_double(s + "/contacts/heat_flow", &shape);
    const std::size_t m = a.size();
    ASSERT_GT(m, 0u);
    ASSERT_EQ(shape, (std::vector<std::uint64_t>{m, 3}));
    ASSERT_EQ(h.size(), m);
    double flux_scale = 0;
    std::vector<double> sum(9, 0.0);  // [f][axis] of sum phi r
    for (std::size_t c = 0; c < m; ++c) {
      EXPECT_NEAR(h[c], 2.0 * a[c] * ks, 1e-14 * h[c]) << s << " contact " << c;
      const auto i = static_cast<std::size_t>(pairs[2 * c]), j = static_cast<std::size_t>(pairs[2 * c + 1]);
      for (std::size_t fld = 0; fld < 3; ++fld) {
        // T_j at the nearest image x_i + r: the stored T_j plus G_f . (image - x_j).
        const double shift = x[3 * i + fld] + branch[3 * c + fld] - x[3 * j + fld];
        const double tj_image = temperature[3 * j + fld] + g * shift;
        const double expected = h[c] * (temperature[3 * i + fld] - tj_image);
        const double scale = h[c] * (std::abs(temperature[3 * i + fld]) + std::abs(tj_image) + 1.0);
        EXPECT_NEAR(phi[3 * c + fld], expected, 1e-12 * scale) << s << " contact " << c << " field " << fld;
        for (std::size_t ax = 0; ax < 3; ++ax) {
          sum[3 * fld + ax] += phi[3 * c + fld] * branch[3 * c + ax];
          flux_scale = std::max(flux_scale, std::abs(phi[3 * c + fld] * branch[3 * c + ax]));
        }
      }
    }
    // The snapshot's step wrote a row too (always the last one): the same
    // contacts and temperatures, so sum phi r / V is q_cond up to the order
    // of the sum.
    const long row = row_at(times, f.read_attribute_double(s, "time"));
    if (row < 0) continue;
    ++matched;
    for (std::size_t k = 0; k < 9; ++k)
      EXPECT_NEAR(sum[k] / volume[row], q_cond[9 * row + k], 1e-12 * static_cast<double>(m) * flux_scale / volume[row])
          << s << " field " << k / 3 << " axis " << k % 3;
  }
  EXPECT_GE(matched, 1);
}

TEST_F(OutputSchemaRun, CompressedOutputReadsBackEqualToThePlainOne) {
  const io::Hdf5File a = io::Hdf5File::open_read(plain().string());
  const io::Hdf5File b = io::Hdf5File::open_read(compressed().string());
  std::vector<std::string> da, db;
  collect_datasets(a, "/", da);
  collect_datasets(b, "/", db);
  ASSERT_EQ(da, db);
  long compressed_snapshot_datasets = 0;
  for (const std::string& d : da) {
    const bool integer = d.find("/ids") != d.npos || d.find("/pairs") != d.npos || d.find("_nodes") != d.npos;
    std::vector<std::uint64_t> sa, sb;
    if (integer) {
      EXPECT_EQ(a.read_int(d, &sa), b.read_int(d, &sb)) << d;
    } else {
      const std::vector<double> va = a.read_double(d, &sa), vb = b.read_double(d, &sb);
      ASSERT_EQ(va.size(), vb.size()) << d;
      // Bitwise (NaN included): compression is lossless and changes no result.
      EXPECT_EQ(0, std::memcmp(va.data(), vb.data(), va.size() * sizeof(double))) << d;
    }
    EXPECT_EQ(sa, sb) << d;
    EXPECT_FALSE(a.is_compressed(d)) << d;
    if (d.rfind("/snapshots/", 0) == 0) {
      const bool empty = std::find(sb.begin(), sb.end(), 0u) != sb.end();
      EXPECT_EQ(b.is_compressed(d), !empty) << d;
      compressed_snapshot_datasets += b.is_compressed(d) ? 1 : 0;
    } else {
      EXPECT_FALSE(b.is_compressed(d)) << d;
    }
  }
  EXPECT_GT(compressed_snapshot_datasets, 20);
  // The same run: the same identity and, timings aside, the same root attributes.
  EXPECT_EQ(a.read_attribute_string("/", "config_hash"), b.read_attribute_string("/", "config_hash"));
  EXPECT_EQ(a.list_attributes("/"), b.list_attributes("/"));
  EXPECT_EQ(parse_config(b.read_attribute_string("/", "config")).output.compression, true);
  EXPECT_EQ(a.read_attribute_string("/", "config").find("\ncompression = "), std::string::npos);
}

}  // namespace
}  // namespace granheat
