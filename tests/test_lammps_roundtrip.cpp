// Round trip with the real LAMMPS (lmp on PATH; skipped when absent): a
// sheared granheat snapshot exported as a data file is read by LAMMPS and
// written back (read_data, run 0, write_data), and granheat reads that file
// as the same packing: count, box, tilt, positions, diameters, velocities.
// In the same LAMMPS run a gran/hertz/history static evaluation (kn = 2 E,
// no damping: docs/lammps.md) counts the contacts and the virial pressure,
// which must equal granheat's measurement of the same grains; and LAMMPS's
// read_dump reads the exported dump as the same grains.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <regex>
#include <string>

#include "cli_support.hpp"
#include "granheat/app/simulation.hpp"
#include "granheat/io/lammps_data.hpp"
#include "granheat/measure/contact_sums.hpp"
#include "granheat/measure/measurement.hpp"
#include "granheat/scenario/config.hpp"

namespace granheat {
namespace {

namespace fs = std::filesystem;
using namespace cli_test;

const char* const kLammpsInput = R"lmp(units           si
atom_style      sphere
atom_modify     map array
boundary        p p p
newton          off
comm_modify     vel yes
read_data       exported.data
# granheat Fn = E a dn = 2 E sqrt(R_eff) dn^1.5 is gran/hertz/history with kn = 2 E;
# no damping (gamma_n = gamma_t = 0), so the static forces are the elastic ones.
pair_style      gran/hertz/history ${kn} NULL 0.0 NULL 0.4 0
pair_coeff      * *
neighbor        0.3 bin
timestep        1.0e-3
compute         zc all contact/atom
compute         nc all reduce sum c_zc
compute         p all pressure NULL virial
thermo_style    custom step c_nc c_p
run             0
print           "GRANHEAT_CHECK contacts $(c_nc:%.0f) pressure $(c_p:%.15g)"
write_data      lammps.data nocoeff
read_dump       exported.dump ${step} x y z vx vy vz box yes
write_data      from_dump.data nocoeff
)lmp";

void expect_same_packing(const LammpsData& a, const LammpsData& b, const std::string& what) {
  ASSERT_EQ(a.particles.size(), b.particles.size()) << what;
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(a.cell.lengths()[k], b.cell.lengths()[k], 1e-14) << what;
  EXPECT_NEAR(a.cell.shear_offset(), b.cell.shear_offset(), 1e-12) << what;
  EXPECT_EQ(a.lammps_id, b.lammps_id) << what;
  for (std::size_t i = 0; i < a.particles.size(); ++i) {
    // LAMMPS prints 17 significant digits: the same doubles up to the last bit or two.
    EXPECT_LT(a.cell.nearest_image(a.particles.position[i], b.particles.position[i]).branch.norm(), 1e-12)
        << what << ", grain " << i;
    EXPECT_NEAR(a.particles.diameter[i], b.particles.diameter[i], 1e-15) << what;
    EXPECT_LT((a.particles.velocity[i] - b.particles.velocity[i]).norm(), 1e-12) << what;
  }
}

TEST(LammpsRoundTrip, LammpsReadsWritesAndMeasuresTheExportedPacking) {
  const std::string lmp = find_program("lmp");
  if (lmp.empty()) GTEST_SKIP() << "LAMMPS (lmp) is not on PATH: the round trip with LAMMPS is not tested";
  const fs::path dir = fs::temp_directory_path() / ("granheat_lammps_roundtrip_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::vector<std::string> settings = {"grains.count=150",
                                             "thermal.enabled=false",
                                             "thermal.measure_tensor=false",
                                             "loading.strain=0.1",
                                             "output.snapshot_every_strain=0.1",
                                             "preparation.relax_time=20"};
  std::vector<std::string> args = {GRANHEAT_BINARY, "run", kDefaultConfig, "-o", (dir / "run.h5").string(), "--quiet"};
  for (const std::string& s : settings) args.insert(args.end(), {"--set", s});
  Result r = run(args, dir / "run.log");
  ASSERT_EQ(r.code, 0) << r.output;
  for (const char* format : {"lammps-data", "lammps-dump"}) {
    const std::string file = std::string("exported.") + (format == std::string("lammps-data") ? "data" : "dump");
    r = run({GRANHEAT_BINARY, "export", (dir / "run.h5").string(), "--format", format, "-o", (dir / file).string()},
            dir / "export.log");
    ASSERT_EQ(r.code, 0) << r.output;
  }
  std::string dump_step;
  {
    std::ifstream dump(dir / "exported.dump");
    std::getline(dump, dump_step);
    std::getline(dump, dump_step);
  }

  const Config config = load_config(kDefaultConfig, settings);
  std::ofstream(dir / "in.lmp") << kLammpsInput;
  r = run({lmp, "-in", "in.lmp", "-log", "log.lammps", "-var", "kn",
           std::to_string(2.0 * config.material.youngs_modulus), "-var", "step", dump_step},
          dir / "lmp.out", dir);
  ASSERT_EQ(r.code, 0) << r.output;

  const LammpsData exported = read_lammps_data((dir / "exported.data").string());
  ASSERT_NE(exported.cell.shear_offset(), 0.0) << "the snapshot should be sheared (a tilted box)";
  expect_same_packing(exported, read_lammps_data((dir / "lammps.data").string()), "read_data + write_data");
  expect_same_packing(exported, read_lammps_data((dir / "from_dump.data").string()), "read_dump of the dump");

  std::smatch match;
  ASSERT_TRUE(std::regex_search(r.output, match, std::regex("GRANHEAT_CHECK contacts ([0-9]+) pressure (\\S+)")))
      << r.output;
  const double lammps_contacts = 0.5 * std::stod(match[1]);  // contact/atom counts each contact at both grains
  const double lammps_pressure = std::stod(match[2]);

  // granheat's measurement of the same grains at rest (no damping force, no
  // tangential history: the elastic normal forces alone).
  LammpsData data = read_lammps_data((dir / "exported.data").string());
  for (std::size_t i = 0; i < data.particles.size(); ++i) {
    data.particles.velocity[i].setZero();
    data.particles.angular_velocity[i].setZero();
  }
  Simulation sim(config, data.particles, data.cell);
  ContactSums sums;
  compute_contact_forces(sim.particles(), sim.cell(), sim.contacts(), sim.model(), 0.0, sums);
  const Measurement m = measure_state(sim.particles(), sim.cell(), sums, 0.0, 0.0);
  const double pressure = m.sigma.trace() / 3.0;
  std::cout << "contacts: granheat " << m.contacts << ", LAMMPS " << lammps_contacts << "; pressure: granheat "
            << pressure << ", LAMMPS " << lammps_pressure << "\n";
  ASSERT_GT(m.contacts, 100);
  EXPECT_NEAR(lammps_contacts, static_cast<double>(m.contacts), 0.01 * static_cast<double>(m.contacts));
  EXPECT_NEAR(lammps_pressure, pressure, 0.01 * pressure) << "granheat " << pressure << ", LAMMPS " << lammps_pressure;
  std::error_code ignored;
  fs::remove_all(dir, ignored);
}

}  // namespace
}  // namespace granheat
