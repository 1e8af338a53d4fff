// granheat export (app/export.hpp) through the binary: a LAMMPS dump with
// the triclinic box of the Lees-Edwards cell and the documented columns, a
// data file granheat reads back, every frame with --all, and bad input (a
// missing snapshot, an unwritable path, a file that is not a granheat
// output): exit 2, one line naming it, nothing written.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "cli_support.hpp"
#include "granheat/io/hdf5_file.hpp"
#include "granheat/io/lammps_data.hpp"

namespace granheat {
namespace {

namespace fs = std::filesystem;
using namespace cli_test;

class ExportTest : public ::testing::Test {
 protected:
  // One small sheared run (two snapshots) for every test of the suite.
  static void SetUpTestSuite() {
    dir_ = fs::temp_directory_path() / ("granheat_export_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    output_ = dir_ / "run.h5";
    const Result r = run(
        {GRANHEAT_BINARY, "run", kDefaultConfig, "-o", output_.string(), "--quiet", "--set", "grains.count=60", "--set",
         "loading.strain=0.1", "--set", "output.snapshot_every_strain=0.05", "--set", "preparation.relax_time=20"},
        dir_ / "run.log");
    ASSERT_EQ(r.code, 0) << r.output;
  }
  static void TearDownTestSuite() {
    std::error_code ignored;
    fs::remove_all(dir_, ignored);
  }
  static Result export_run(const std::vector<std::string>& args) {
    std::vector<std::string> all = {GRANHEAT_BINARY, "export"};
    all.insert(all.end(), args.begin(), args.end());
    return run(all, dir_ / "export.log");
  }
  static inline fs::path dir_, output_;
};

std::vector<std::string> lines_of(const fs::path& p) {
  std::ifstream in(p);
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

TEST_F(ExportTest, DumpHasTheShearedBoxAndTheColumns) {
  const fs::path dump = dir_ / "one.dump";
  const Result r = export_run({output_.string(), "--format", "lammps-dump", "--snapshot", "1", "-o", dump.string()});
  ASSERT_EQ(r.code, 0) << r.output;
  const io::Hdf5File f = io::Hdf5File::open_read(output_.string());
  const double lx = f.read_attribute_double("/snapshots/000001", "Lx");
  const double offset = f.read_attribute_double("/snapshots/000001", "shear_offset");
  const std::vector<double> d = f.read_double("/snapshots/000001/diameters");
  ASSERT_GT(offset, 0.0);
  const std::vector<std::string> lines = lines_of(dump);
  ASSERT_GE(lines.size(), 9u + 60u);
  EXPECT_EQ(lines[0], "ITEM: TIMESTEP");
  EXPECT_EQ(lines[2], "ITEM: NUMBER OF ATOMS");
  EXPECT_EQ(lines[3], "60");
  EXPECT_EQ(lines[4], "ITEM: BOX BOUNDS xy xz yz pp pp pp");
  double lo = 0, hi = 0, xy = 0;
  std::istringstream(lines[5]) >> lo >> hi >> xy;
  const double wrapped = offset - lx * std::round(offset / lx);
  EXPECT_DOUBLE_EQ(xy, wrapped);
  EXPECT_DOUBLE_EQ(lo, std::min(0.0, wrapped));
  EXPECT_DOUBLE_EQ(hi, lx + std::max(0.0, wrapped));
  EXPECT_EQ(lines[8], "ITEM: ATOMS id type x y z vx vy vz radius omegax omegay omegaz temperature");
  ASSERT_EQ(lines.size(), 9u + 60u);
  for (std::size_t i = 0; i < 60; ++i) {
    std::istringstream row(lines[9 + i]);
    std::vector<double> v;
    for (double x = 0; row >> x;) v.push_back(x);
    ASSERT_EQ(v.size(), 13u) << lines[9 + i];
    EXPECT_EQ(v[0], static_cast<double>(i + 1));
    EXPECT_DOUBLE_EQ(v[8], 0.5 * d[i]);
    // Inside the tilted box: 0 <= x - xy y / Ly < Lx.
    const double ly = f.read_attribute_double("/snapshots/000001", "Ly");
    EXPECT_GE(v[2] - xy * v[3] / ly, -1e-12);
    EXPECT_LT(v[2] - xy * v[3] / ly, lx + 1e-12);
  }
  EXPECT_FALSE(fs::exists(dump.string() + ".tmp"));
}

TEST_F(ExportTest, AllWritesEveryFrameAndDefaultNamesFollowTheOutput) {
  const Result r = export_run({output_.string(), "--format", "lammps-dump", "--all"});
  ASSERT_EQ(r.code, 0) << r.output;
  const fs::path dump = dir_ / "run.dump";
  ASSERT_TRUE(fs::exists(dump)) << r.output;
  int frames = 0;
  for (const std::string& line : lines_of(dump)) frames += line == "ITEM: TIMESTEP";
  EXPECT_EQ(frames, 2);
  const Result data = export_run({output_.string(), "--format", "lammps-data", "--all"});
  ASSERT_EQ(data.code, 0) << data.output;
  EXPECT_TRUE(fs::exists(dir_ / "run.000000.data"));
  EXPECT_TRUE(fs::exists(dir_ / "run.000001.data"));
}

TEST_F(ExportTest, DataFileReadsBackAsTheSnapshot) {
  const fs::path file = dir_ / "last.data";
  const Result r = export_run({output_.string(), "--format", "lammps-data", "-o", file.string()});
  ASSERT_EQ(r.code, 0) << r.output;
  const LammpsData data = read_lammps_data(file.string());
  const io::Hdf5File f = io::Hdf5File::open_read(output_.string());
  const std::string g = "/snapshots/000001";  // the last one
  const std::vector<double> x = f.read_double(g + "/positions"), v = f.read_double(g + "/velocities"),
                            d = f.read_double(g + "/diameters");
  ASSERT_EQ(data.particles.size(), 60u);
  EXPECT_TRUE(data.triclinic);
  const LeesEdwardsCell& cell = data.cell;
  EXPECT_DOUBLE_EQ(cell.lengths().y(), f.read_attribute_double(g, "Ly"));
  EXPECT_NEAR(cell.shear_offset(), f.read_attribute_double(g, "shear_offset"), 1e-12);
  for (std::size_t i = 0; i < 60; ++i) {
    const Vec3 xi(x[3 * i], x[3 * i + 1], x[3 * i + 2]);
    EXPECT_LT(cell.nearest_image(xi, data.particles.position[i]).branch.norm(), 1e-12) << i;
    EXPECT_EQ(data.particles.diameter[i], d[i]);
    EXPECT_EQ(data.particles.velocity[i], Vec3(v[3 * i], v[3 * i + 1], v[3 * i + 2]));
  }
}

TEST_F(ExportTest, BadInputIsOneLineExitTwoAndNothingWritten) {
  const fs::path target = dir_ / "bad.dump";
  Result r = export_run({output_.string(), "--format", "lammps-dump", "--snapshot", "7", "-o", target.string()});
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("no snapshot 7"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(output_.string()), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(target));

  r = export_run({output_.string(), "--format", "lammps-dump", "-o", (dir_ / "no" / "such" / "x.dump").string()});
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find((dir_ / "no" / "such" / "x.dump").string()), std::string::npos) << r.output;

  const fs::path text = dir_ / "not_hdf5.h5";
  std::ofstream(text) << "not an HDF5 file\n";
  r = export_run({text.string(), "--format", "lammps-data", "-o", target.string()});
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find(text.string()), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(target));

  {
    io::Hdf5File other = io::Hdf5File::create((dir_ / "other.h5").string());
    other.create_group("/data");
  }
  r = export_run({(dir_ / "other.h5").string(), "--format", "lammps-data", "-o", target.string()});
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("not a granheat output"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(target));

  r = export_run({output_.string(), "--format", "xyz"});
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("--format"), std::string::npos) << r.output;
  for (const Result* each : {&r}) EXPECT_EQ(std::count(each->output.begin(), each->output.end(), '\n'), 1);
}

}  // namespace
}  // namespace granheat
