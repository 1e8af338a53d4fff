// LAMMPS data reader (io/lammps_data.hpp): the peers' common packing, small
// hand-written files, a write/read round trip, and malformed files that must
// each give an IoError naming the file, the line and what is wrong.
#include "granheat/io/lammps_data.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <random>
#include <sstream>
#include <string>

#include "granheat/core/error.hpp"

namespace {

namespace fs = std::filesystem;
using granheat::IoError;
using granheat::LammpsData;
using granheat::Real;
using granheat::Vec3;

// The peers' common packing, beside the checkout (../shared/bench/peers).
const char* const kPeersPacking = GRANHEAT_SOURCE_DIR "/../shared/bench/peers/common/packed.data";

class LammpsDataTest : public ::testing::Test {
 public:
  std::string write(const std::string& name, const std::string& text) const {
    const std::string path = (dir_ / name).string();
    std::ofstream(path, std::ios::binary) << text;
    return path;
  }

 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("granheat_lammps_" + std::string(info->name()) + "_" + std::to_string(std::random_device{}()));
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ignored;
    fs::remove_all(dir_, ignored);
  }
  fs::path dir_;
};

// Reads `text` as a file and returns the IoError message (fails if none).
std::string error_of(const LammpsDataTest& t, const std::string& name, const std::string& text,
                     std::string* path_out = nullptr);

template <class F>
std::string io_error_message(F&& f) {
  try {
    f();
  } catch (const IoError& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "expected granheat::IoError, got another exception: " << e.what();
    return {};
  }
  ADD_FAILURE() << "expected granheat::IoError, nothing was thrown";
  return {};
}

// A small valid file: 3 grains, origin not at 0, tilt, unordered ids,
// comments, a Masses and a Pair Coeffs section, velocities.
const char* const kSmall = R"(granheat test file  # title comment is part of the title

3 atoms
1 atom types

-1.0 1.0 xlo xhi    # Lx = 2
 0.5 3.5 ylo yhi
 0   2   zlo zhi
0.3 0 0 xy xz yz

Masses

1 1.0

Pair Coeffs # gran/hertz/history

1

Atoms # sphere

3 1 0.5 2.0   0.5 1.0 1.0 0 0 0
1 1 0.4 1.0  -0.5 0.6 0.1 0 0 1
2 1 0.6 3.0   1.2 3.4 1.9

Velocities

2 0.1 0.2 0.3 0.4 0.5 0.6
1 1 2 3 4 5 6
3 -1 -2 -3 -4 -5 -6
)";

TEST_F(LammpsDataTest, ReadsPeersPacking) {
  if (!fs::exists(kPeersPacking)) GTEST_SKIP() << kPeersPacking << " not present";
  const LammpsData data = granheat::read_lammps_data(kPeersPacking);
  const auto& p = data.particles;
  ASSERT_EQ(p.size(), 5000u);
  EXPECT_EQ(data.atom_style, "sphere");
  EXPECT_EQ(data.atom_types, 1);
  EXPECT_TRUE(data.has_velocities);
  EXPECT_TRUE(data.triclinic);  // tilt line "0 0 0 xy xz yz"
  EXPECT_EQ(data.cell.shear_offset(), 0.0);
  const Real L = 0.0162083041239702;
  for (int a = 0; a < 3; ++a) EXPECT_DOUBLE_EQ(data.cell.lengths()[a], L);
  for (std::size_t i = 0; i < p.size(); ++i) {
    ASSERT_GE(p.diameter[i], 0.9e-3);
    ASSERT_LE(p.diameter[i], 1.1e-3);
    const Real d = p.diameter[i];
    ASSERT_NEAR(p.mass[i], 2500.0 * std::numbers::pi * d * d * d / 6.0, 1e-12 * p.mass[i]);
    ASSERT_NEAR(p.inertia[i], p.mass[i] * d * d / 10.0, 1e-12 * p.inertia[i]);
    for (int a = 0; a < 3; ++a) {
      ASSERT_GE(p.position[i][a], 0.0);
      ASSERT_LT(p.position[i][a], L);
    }
    ASSERT_EQ(data.lammps_id[i], static_cast<std::int64_t>(i + 1));
  }
  const Real nu = p.solid_volume() / data.cell.volume();
  EXPECT_NEAR(nu, 0.62, 0.005);
  EXPECT_NEAR(p.mean_diameter(), 1e-3, 0.01e-3);
  // First Atoms / Velocities lines of the file: id 4600.
  const std::size_t g = 4599;
  EXPECT_DOUBLE_EQ(p.diameter[g], 0.00094449887849);
  EXPECT_DOUBLE_EQ(p.position[g].x(), 0.009335149730248852);
  EXPECT_DOUBLE_EQ(p.position[g].z(), 7.768753513404302e-06);
  EXPECT_DOUBLE_EQ(p.velocity[g].x(), 2.7839554524139174e-05);
  EXPECT_DOUBLE_EQ(p.angular_velocity[g].z(), -0.0615427419644468);

  // The LIGGGHTS copy without the tilt line gives the same grains.
  const std::string ortho = std::string(GRANHEAT_SOURCE_DIR) + "/../shared/bench/peers/common/packed_ortho.data";
  if (fs::exists(ortho)) {
    const LammpsData o = granheat::read_lammps_data(ortho);
    EXPECT_FALSE(o.triclinic);
    ASSERT_EQ(o.particles.size(), p.size());
    EXPECT_EQ(o.particles.position, p.position);
    EXPECT_EQ(o.particles.diameter, p.diameter);
  }
}

TEST_F(LammpsDataTest, SmallFileMapping) {
  const LammpsData data = granheat::read_lammps_data(write("small.data", kSmall));
  const auto& p = data.particles;
  ASSERT_EQ(p.size(), 3u);
  EXPECT_EQ(data.title, "granheat test file  # title comment is part of the title");
  EXPECT_EQ(data.atom_style, "sphere");
  EXPECT_TRUE(data.has_velocities);
  EXPECT_EQ(data.origin, Vec3(-1.0, 0.5, 0.0));
  EXPECT_EQ(data.cell.lengths(), Vec3(2.0, 3.0, 2.0));
  EXPECT_DOUBLE_EQ(data.tilt_xy, 0.3);
  EXPECT_DOUBLE_EQ(data.cell.shear_offset(), 0.3);
  EXPECT_EQ(data.cell.shear_rate(), 0.0);
  EXPECT_EQ(data.lammps_id, (std::vector<std::int64_t>{1, 2, 3}));
  EXPECT_EQ(p.id, (std::vector<granheat::Index>{0, 1, 2}));
  // Sorted by id, shifted by -origin.
  EXPECT_DOUBLE_EQ(p.diameter[0], 0.4);
  EXPECT_DOUBLE_EQ(p.diameter[1], 0.6);
  EXPECT_DOUBLE_EQ(p.diameter[2], 0.5);
  EXPECT_NEAR((p.position[0] - Vec3(0.5, 0.1, 0.1)).norm(), 0.0, 1e-14);
  EXPECT_NEAR((p.position[1] - Vec3(2.2 - 2.0, 2.9, 1.9)).norm(), 0.0, 1e-14);  // x = 2.2 wraps to 0.2
  EXPECT_NEAR((p.position[2] - Vec3(1.5, 0.5, 1.0)).norm(), 0.0, 1e-14);
  // Masses from density (the Masses section is ignored for spheres).
  EXPECT_NEAR(p.mass[1], 3.0 * std::numbers::pi * 0.216 / 6.0, 1e-14);
  EXPECT_NEAR(p.inertia[1], p.mass[1] * 0.36 / 10.0, 1e-14);
  EXPECT_EQ(p.velocity[0], Vec3(1, 2, 3));
  EXPECT_EQ(p.angular_velocity[0], Vec3(4, 5, 6));
  EXPECT_EQ(p.velocity[1], Vec3(0.1, 0.2, 0.3));
  EXPECT_EQ(p.angular_velocity[2], Vec3(-4, -5, -6));
  for (std::size_t i = 0; i < p.size(); ++i) {
    EXPECT_EQ(p.conductivity[i], 1.0);
  }
}

TEST_F(LammpsDataTest, WrapsAcrossTheTiltedBoundaryAndNegativeTilt) {
  // y above the box: the image one box down is at x - xy (LAMMPS triclinic
  // = Lees-Edwards convention); negative xy wraps into [0, Lx).
  const std::string text =
      "t\n\n1 atoms\n1 atom types\n0 2 xlo xhi\n0 2 ylo yhi\n0 2 zlo zhi\n-0.5 0 0 xy xz yz\n\n"
      "Atoms\n\n1 1 0.5 1 1.0 2.25 1.0\n";
  const LammpsData data = granheat::read_lammps_data(write("tilt.data", text));
  EXPECT_TRUE(data.atom_style.empty());
  EXPECT_DOUBLE_EQ(data.cell.shear_offset(), 1.5);
  EXPECT_FALSE(data.has_velocities);
  EXPECT_NEAR((data.particles.position[0] - Vec3(1.5, 0.25, 1.0)).norm(), 0.0, 1e-14);
  EXPECT_EQ(data.particles.velocity[0], Vec3::Zero());
}

TEST_F(LammpsDataTest, GranularStyleCrlfAndOptions) {
  const std::string text =
      "LIGGGHTS data\r\n\r\n2 atoms\r\n1 atom types\r\n0 1 xlo xhi\r\n0 1 ylo yhi\r\n0 1 zlo zhi\r\n\r\n"
      "Atoms # granular\r\n\r\n1 1 0.1 2500 0.5 0.5 0.5\r\n2 1 0.1 2500 0.7 0.5 0.5\r\n";
  granheat::LammpsDataOptions options;
  options.conductivity = 2.5;
  options.heat_capacity = 800.0;
  const LammpsData data = granheat::read_lammps_data(write("granular.data", text), options);
  EXPECT_EQ(data.atom_style, "granular");
  ASSERT_EQ(data.particles.size(), 2u);
  EXPECT_EQ(data.particles.conductivity[1], 2.5);
  EXPECT_NEAR(data.particles.heat_capacity[1], 800.0 * data.particles.mass[1], 1e-15);
}

TEST_F(LammpsDataTest, WriteReadRoundTrip) {
  const LammpsData a = granheat::read_lammps_data(write("small.data", kSmall));
  const std::string out = (dir_ / "out.data").string();
  granheat::write_lammps_data(out, a.particles, a.cell, "round trip");
  const LammpsData b = granheat::read_lammps_data(out);
  ASSERT_EQ(b.particles.size(), a.particles.size());
  EXPECT_EQ(b.title, "round trip");
  EXPECT_EQ(b.cell.lengths(), a.cell.lengths());
  EXPECT_NEAR(b.cell.shear_offset(), a.cell.shear_offset(), 1e-15);
  for (std::size_t i = 0; i < a.particles.size(); ++i) {
    EXPECT_EQ(b.particles.position[i], a.particles.position[i]);
    EXPECT_EQ(b.particles.velocity[i], a.particles.velocity[i]);
    EXPECT_EQ(b.particles.angular_velocity[i], a.particles.angular_velocity[i]);
    EXPECT_EQ(b.particles.diameter[i], a.particles.diameter[i]);
    EXPECT_NEAR(b.particles.mass[i], a.particles.mass[i], 1e-15 * a.particles.mass[i]);
  }
  EXPECT_THROW(granheat::write_lammps_data((dir_ / "no" / "such" / "dir.data").string(), a.particles, a.cell), IoError);
}

std::string error_of(const LammpsDataTest& t, const std::string& name, const std::string& text, std::string* path_out) {
  const std::string path = t.write(name, text);
  if (path_out) *path_out = path;
  return io_error_message([&] { granheat::read_lammps_data(path); });
}

// Header + box of a valid 2-grain file; `atoms` replaces the Atoms section.
std::string with_atoms(const std::string& count_line, const std::string& atoms) {
  return "title\n\n" + count_line + "\n1 atom types\n\n0 1 xlo xhi\n0 1 ylo yhi\n0 1 zlo zhi\n\nAtoms # sphere\n\n" +
         atoms;
}
const char* const kTwoAtoms = "1 1 0.1 1 0.2 0.2 0.2\n2 1 0.1 1 0.6 0.6 0.6\n";

struct BadCase {
  const char* name;
  std::string text;
  int line;            // expected line in the message (0: no line number)
  const char* expect;  // substring of the message
};

TEST_F(LammpsDataTest, MalformedFilesGiveUsefulErrors) {
  const std::string box = "0 1 xlo xhi\n0 1 ylo yhi\n0 1 zlo zhi\n";
  const std::vector<BadCase> cases = {
      {"empty", "", 0, "empty file"},
      {"title_only", "title\n", 1, "file ends in the header"},
      {"no_atoms_section", "title\n\n2 atoms\n1 atom types\n" + box, 7, "no 'Atoms' section"},
      {"no_atom_count", "title\n\n1 atom types\n" + box + "\nAtoms\n\n" + kTwoAtoms, 8, "no 'N atoms' line"},
      {"missing_box_line", "title\n\n2 atoms\n0 1 xlo xhi\n0 1 ylo yhi\n\nAtoms\n\n" + std::string(kTwoAtoms), 7,
       "no 'zlo zhi' line"},
      {"inverted_box", "title\n\n2 atoms\n1 0 xlo xhi\n", 4, "hi > lo"},
      {"bad_box_number", "title\n\n2 atoms\n0 1x xlo xhi\n", 4, "expected a number for xlo xhi, got '1x'"},
      {"unknown_header", "title\n\n2 atoms\n7 widgets\n", 4, "unrecognised header keyword 'widgets'"},
      {"count_without_keyword", "title\n\n2\n", 3, "has no keyword"},
      {"negative_count", "title\n\n-2 atoms\n", 3, "negative count"},
      {"zero_atoms", "title\n\n0 atoms\n", 3, "0 atoms"},
      {"bonds", "title\n\n2 atoms\n3 bonds\n", 4, "3 bonds"},
      {"tilt_xz", "title\n\n2 atoms\n" + box + "0 0.1 0 xy xz yz\n\nAtoms\n\n" + kTwoAtoms, 0, "tilt xz"},
      {"count_too_large", with_atoms("3 atoms", kTwoAtoms), 13, "file ends after 2 of the 3 lines of section 'Atoms'"},
      {"count_too_large_next_section",
       with_atoms("3 atoms", std::string(kTwoAtoms) + "\nVelocities\n\n1 0 0 0 0 0 0\n"), 15,
       "has only 2 of its 3 lines before 'Velocities'"},
      {"count_too_small", with_atoms("1 atoms", kTwoAtoms), 13, "more than the 1 lines of section 'Atoms'"},
      {"truncated_line", with_atoms("2 atoms", "1 1 0.1 1 0.2 0.2 0.2\n2 1 0.1 1 0.6\n"), 13, "has 5 columns"},
      {"truncated_number", with_atoms("2 atoms", "1 1 0.1 1 0.2 0.2 0.2\n2 1 0.1 1 0.6 0.6 0.6e\n"), 13,
       "expected a number for z, got '0.6e'"},
      {"nan_coordinate", with_atoms("2 atoms", "1 1 0.1 1 0.2 nan 0.2\n2 1 0.1 1 0.6 0.6 0.6\n"), 12,
       "y must be finite"},
      {"inf_coordinate", with_atoms("2 atoms", "1 1 0.1 1 0.2 inf 0.2\n2 1 0.1 1 0.6 0.6 0.6\n"), 12,
       "y must be finite"},
      {"far_outside", with_atoms("2 atoms", "1 1 0.1 1 0.2 0.2 0.2\n2 1 0.1 1 0.6 9.5 0.6\n"), 13,
       "far outside the box"},
      {"negative_diameter", with_atoms("2 atoms", "1 1 -0.1 1 0.2 0.2 0.2\n2 1 0.1 1 0.6 0.6 0.6\n"), 12,
       "diameter of atom 1 must be > 0"},
      {"zero_density", with_atoms("2 atoms", "1 1 0.1 0 0.2 0.2 0.2\n2 1 0.1 1 0.6 0.6 0.6\n"), 12,
       "density of atom 1 must be > 0"},
      {"bad_type", with_atoms("2 atoms", "1 2 0.1 1 0.2 0.2 0.2\n2 1 0.1 1 0.6 0.6 0.6\n"), 12,
       "atom type 2 of atom 1 is outside [1, 1]"},
      {"float_id", with_atoms("2 atoms", "1.5 1 0.1 1 0.2 0.2 0.2\n2 1 0.1 1 0.6 0.6 0.6\n"), 12,
       "expected an integer atom id, got '1.5'"},
      {"zero_id", with_atoms("2 atoms", "0 1 0.1 1 0.2 0.2 0.2\n2 1 0.1 1 0.6 0.6 0.6\n"), 12,
       "atom id must be positive"},
      {"duplicate_id", with_atoms("2 atoms", "2 1 0.1 1 0.2 0.2 0.2\n2 1 0.1 1 0.6 0.6 0.6\n"), 13,
       "atom id 2 appears twice (lines 12 and 13)"},
      {"bad_image_flag", with_atoms("2 atoms", "1 1 0.1 1 0.2 0.2 0.2 0 0 x\n2 1 0.1 1 0.6 0.6 0.6\n"), 12,
       "expected an integer image flag"},
      {"atomic_style",
       "title\n\n2 atoms\n1 atom types\n" + box + "\nAtoms # atomic\n\n1 1 0.2 0.2 0.2\n2 1 0.6 0.6 0.6\n", 9,
       "atom style 'atomic' is not supported"},
      {"unsupported_section", with_atoms("2 atoms", std::string(kTwoAtoms) + "\nBonds\n\n1 1 1 2\n"), 15,
       "section 'Bonds' is not supported"},
      {"second_atoms", with_atoms("2 atoms", std::string(kTwoAtoms) + "\nAtoms\n\n" + kTwoAtoms), 15,
       "second 'Atoms' section"},
      {"velocity_columns", with_atoms("2 atoms", std::string(kTwoAtoms) + "\nVelocities\n\n1 0 0 0\n2 0 0 0 0 0 0\n"),
       17, "Velocities line has 4 columns"},
      {"velocity_unknown_id",
       with_atoms("2 atoms", std::string(kTwoAtoms) + "\nVelocities\n\n1 0 0 0 0 0 0\n7 0 0 0 0 0 0\n"), 18,
       "atom id 7 is not in the Atoms section"},
      {"velocity_duplicate_id",
       with_atoms("2 atoms", std::string(kTwoAtoms) + "\nVelocities\n\n1 0 0 0 0 0 0\n1 0 0 0 0 0 0\n"), 18,
       "atom id 1 appears twice"},
      {"velocities_truncated", with_atoms("2 atoms", std::string(kTwoAtoms) + "\nVelocities\n\n1 0 0 0 0 0 0\n"), 17,
       "file ends after 1 of the 2 lines of section 'Velocities'"},
      {"nul_byte", std::string("title\n\n2 at\0oms\n", 16), 3, "NUL byte"},
      {"huge_count", "title\n\n99999999999999999999999 atoms\n", 3, "out of range"},
      {"too_many_atoms", "title\n\n9999999999 atoms\n", 3, "exceed what granheat indexes"},
  };
  for (const BadCase& c : cases) {
    SCOPED_TRACE(c.name);
    std::string path;
    const std::string msg = error_of(*this, std::string(c.name) + ".data", c.text, &path);
    EXPECT_NE(msg.find(path), std::string::npos) << msg;
    EXPECT_NE(msg.find(c.expect), std::string::npos) << "message: " << msg;
    if (c.line > 0) {
      EXPECT_NE(msg.find(path + ":" + std::to_string(c.line) + ":"), std::string::npos) << msg;
    }
  }
}

TEST_F(LammpsDataTest, MissingFileAndDirectory) {
  const std::string missing = (dir_ / "missing.data").string();
  std::string msg = io_error_message([&] { granheat::read_lammps_data(missing); });
  EXPECT_NE(msg.find(missing), std::string::npos) << msg;
  EXPECT_NE(msg.find("cannot open"), std::string::npos) << msg;
  msg = io_error_message([&] { granheat::read_lammps_data(dir_.string()); });
  EXPECT_NE(msg.find("directory"), std::string::npos) << msg;
}

TEST_F(LammpsDataTest, EveryTruncationOfAValidFileFailsCleanly) {
  // Cutting the small file anywhere either still parses (the cut fell after
  // the last needed character) or gives an IoError: never another exception.
  const std::string full = kSmall;
  int errors = 0;
  for (std::size_t n = 0; n < full.size(); ++n) {
    std::istringstream in(full.substr(0, n));
    try {
      (void)granheat::parse_lammps_data(in, "cut");
    } catch (const IoError&) {
      ++errors;
    }
  }
  EXPECT_GT(errors, static_cast<int>(full.size()) / 2);
}

}  // namespace
