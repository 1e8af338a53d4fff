// grains.data_file (scenario/packing_file.hpp): a run starts from a LAMMPS
// data file; the count (and unless given the diameter and density) come from
// the file, mismatches are errors naming the key, the file and the line, and
// the binary shears a packing from its data file (a small one made here, and
// the peers' LAMMPS-made packing when ../shared is present).
#include "granheat/scenario/packing_file.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "cli_support.hpp"
#include "granheat/core/error.hpp"
#include "granheat/io/hdf5_file.hpp"
#include "granheat/io/lammps_data.hpp"
#include "granheat/scenario/config.hpp"
#include "granheat/scenario/sample.hpp"

namespace granheat {
namespace {

namespace fs = std::filesystem;

fs::path scratch(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("granheat_packing_" + std::to_string(::getpid())) / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// A loose packing of `n` grains of granheat's generator, as a data file.
fs::path loose_packing_file(const fs::path& path, int n) {
  const Config config = parse_config("", {"grains.count=" + std::to_string(n), "grains.seed=3"});
  LeesEdwardsCell cell;
  const Particles p = make_loose_packing(config, cell);
  write_lammps_data(path.string(), p, cell, "loose test packing");
  return path;
}

const char* const kTwoAtoms = R"(two grains

2 atoms
1 atom types

0 4 xlo xhi
0 4 ylo yhi
0 4 zlo zhi

Atoms # sphere

1 1 1.0 2.0 1.0 1.0 1.0
2 1 1.0 2.0 1.8 1.0 1.0
)";

template <class E, class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const E& e) {
    return e.what();
  }
  ADD_FAILURE() << "expected an error";
  return {};
}

TEST(PackingFile, CountDiameterAndDensityComeFromTheFileRelativeToTheConfig) {
  const fs::path dir = scratch("relative");
  fs::create_directories(dir / "configs");
  loose_packing_file(dir / "packing.data", 50);
  std::ofstream(dir / "configs" / "run.toml") << "[grains]\ndata_file = \"../packing.data\"\n";
  const Config c = load_config((dir / "configs" / "run.toml").string());
  EXPECT_EQ(fs::path(c.grains.data_file), (dir / "configs" / ".." / "packing.data").lexically_normal());
  EXPECT_EQ(c.grains.count, 50);
  const LammpsData data = read_lammps_data(c.grains.data_file);
  EXPECT_NEAR(c.grains.diameter, data.particles.mean_diameter(), 1e-12);
  EXPECT_NEAR(c.material.density, Config{}.material.density, 1e-12);  // the generator's density, written per atom
  // The resolved config names the file and reads back without reading it again.
  const std::string toml = config_to_toml(c);
  EXPECT_NE(toml.find("data_file = "), std::string::npos);
  EXPECT_EQ(parse_config(toml).grains.count, 50);
  // A config without a data file writes neither key (its resolved text is unchanged).
  EXPECT_EQ(config_to_toml(Config{}).find("data_file"), std::string::npos);
  EXPECT_EQ(config_to_toml(Config{}).find("max_overlap"), std::string::npos);
}

TEST(PackingFile, ACountThatContradictsTheFileIsAnErrorNamingBoth) {
  const fs::path dir = scratch("count");
  const fs::path file = loose_packing_file(dir / "packing.data", 40);
  try {
    parse_config("", {"grains.data_file=\"" + file.string() + "\"", "grains.count=41"});
    ADD_FAILURE() << "grains.count = 41 with a file of 40 atoms must be refused";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key, "grains.count");
    EXPECT_NE(std::string(e.what()).find("40 atoms"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(file.string()), std::string::npos) << e.what();
  }
  // The same count is not a contradiction.
  EXPECT_EQ(parse_config("", {"grains.data_file=\"" + file.string() + "\"", "grains.count=40"}).grains.count, 40);
  // A resolved config (count, diameter and density given) is checked when the run loads the file.
  Config c = parse_config(
      "", {"grains.data_file=\"" + file.string() + "\"", "grains.count=41", "grains.diameter=1", "material.density=2"});
  LeesEdwardsCell cell;
  const std::string why = error_of<ConfigError>([&] { (void)load_packing(c, cell); });
  EXPECT_NE(why.find("grains.count"), std::string::npos) << why;
}

TEST(PackingFile, OverlapsBeyondTheStatedFractionNameBothLines) {
  const fs::path dir = scratch("overlap");
  const fs::path file = dir / "two.data";
  std::ofstream(file) << kTwoAtoms;  // centres 0.8 apart, d = 1: overlap 0.2 of d
  const std::string why =
      error_of<IoError>([&] { (void)parse_config("", {"grains.data_file=\"" + file.string() + "\""}); });
  EXPECT_NE(why.find(file.string() + ":12:"), std::string::npos) << why;
  EXPECT_NE(why.find("line 13"), std::string::npos) << why;
  EXPECT_NE(why.find("grains.max_overlap = 0.1"), std::string::npos) << why;
  EXPECT_NE(why.find("0.2 of their pair diameter"), std::string::npos) << why;
  // Not an overlap error when the limit allows it (two grains are then
  // refused for another reason: too few for a periodic cell).
  try {
    (void)parse_config("", {"grains.data_file=\"" + file.string() + "\"", "grains.max_overlap=0.25"});
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()).find("max_overlap"), std::string::npos) << e.what();
  }
}

TEST(PackingFile, OverlapAcrossTheShearedBoundaryIsSeen) {
  // Grain 2 sits one box up, shifted by the offset: it touches grain 1
  // only through the Lees-Edwards image.
  Particles p;
  p.add(Vec3(0.5, 0.2, 2.0), 1.0, 1.0, 1.0, 1.0);
  p.add(Vec3(3.5, 9.5, 2.0), 1.0, 1.0, 1.0, 1.0);
  LeesEdwardsCell cell(Vec3(10, 10, 10), 0.0);
  cell.set_shear_offset(3.0);
  const WorstOverlap w = worst_overlap(p, cell);
  EXPECT_NEAR(w.fraction, 0.3, 1e-12);
  cell.set_shear_offset(0.0);
  EXPECT_EQ(worst_overlap(p, cell).fraction, 0.0);
}

TEST(PackingFile, MissingColumnsNameTheLine) {
  const fs::path dir = scratch("columns");
  const fs::path file = dir / "short.data";
  std::string text = kTwoAtoms;
  text.replace(text.find("2 1 1.0 2.0 1.8 1.0 1.0"), 23, "2 1 1.0 1.8 1.0");
  std::ofstream(file) << text;
  const std::string why =
      error_of<IoError>([&] { (void)parse_config("", {"grains.data_file=\"" + file.string() + "\""}); });
  EXPECT_NE(why.find(file.string() + ":13:"), std::string::npos) << why;
  EXPECT_NE(why.find("columns"), std::string::npos) << why;
}

// granheat run from a data file: the preparation compresses the packing
// (the loose start), the run shears it; the snapshot holds the file's grains.
TEST(PackingFile, RunShearsAPackingFromItsDataFile) {
  const fs::path dir = scratch("run");
  loose_packing_file(dir / "packing.data", 120);
  std::ofstream(dir / "run.toml") << R"([grains]
data_file = "packing.data"
[loading]
strain = 0.02
[preparation]
relax_time = 20
[output]
every_strain = 0.01
snapshot_every_strain = 0.02
)";
  const cli_test::Result r = cli_test::run(
      {GRANHEAT_BINARY, "run", (dir / "run.toml").string(), "-o", (dir / "out.h5").string()}, dir / "run.log");
  ASSERT_EQ(r.code, 0) << r.output;
  const io::Hdf5File f = io::Hdf5File::open_read((dir / "out.h5").string());
  EXPECT_EQ(f.read_attribute_string("/", "status"), "complete");
  EXPECT_NE(f.read_attribute_string("/", "config").find("packing.data"), std::string::npos);
  const auto snapshots = f.list_children("/snapshots");
  ASSERT_FALSE(snapshots.empty());
  EXPECT_EQ(f.read_int("/snapshots/" + snapshots.back() + "/ids").size(), 120u);
}

// The peers' packing made by LAMMPS (SI units, 5000 grains), sheared from
// its data file without a compression (compression_time = 0): the run
// keeps its grains and box.
TEST(PackingFile, RunShearsThePeersLammpsPacking) {
  const std::string packing = std::string(GRANHEAT_SOURCE_DIR) + "/../shared/bench/peers/common/packed_ortho.data";
  if (!fs::exists(packing)) GTEST_SKIP() << packing << " not present (the peers' folder ../shared is absent)";
  const fs::path dir = scratch("peers");
  // The peers' E = 1e8 Pa, nu = 0.3 as granheat's E (docs/lammps.md); the
  // stress of their packing; a few hundred steps of shear.
  std::ofstream(dir / "run.toml") << "[material]\nyoungs_modulus = 3.663e7\nrolling = false\ntwisting = false\n"
                                  << "[grains]\ndata_file = \"" << packing << "\"\n"
                                  << R"([loading]
normal_stress = 1.52e5
shear_rate = 10.0
strain = 2e-4
[preparation]
compression_time = 0
relax_time = 0
[numerics]
skin = 0.1
[output]
every_strain = 1e-4
snapshot_every_strain = 2e-4
checkpoint_every_strain = 0
)";
  const cli_test::Result r = cli_test::run(
      {GRANHEAT_BINARY, "run", (dir / "run.toml").string(), "-o", (dir / "out.h5").string()}, dir / "run.log");
  ASSERT_EQ(r.code, 0) << r.output;
  const io::Hdf5File f = io::Hdf5File::open_read((dir / "out.h5").string());
  EXPECT_EQ(f.read_attribute_string("/", "status"), "complete");
  const auto snapshots = f.list_children("/snapshots");
  ASSERT_FALSE(snapshots.empty());
  const std::string g = "/snapshots/" + snapshots.back();
  EXPECT_EQ(f.read_int(g + "/ids").size(), 5000u);
  EXPECT_NEAR(f.read_attribute_double(g, "Lx"), 0.0162083041239702, 1e-15);
  EXPECT_GT(f.read_attribute_double(g, "strain"), 1.5e-4);
  EXPECT_GT(f.read_attribute_double(g, "shear_offset"), 0.0);
}

}  // namespace
}  // namespace granheat
