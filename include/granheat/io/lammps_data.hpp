#pragma once
// Reader (and a small writer) for LAMMPS / LIGGGHTS data files of finite-size
// spheres, so that granheat can start from exactly the packing the peer codes
// use (bench/, docs/bench.md).
//
// Supported (the subset write_data produces for granular runs):
//   line 1               title, ignored
//   header               "N atoms", "N atom types", "xlo xhi", "ylo yhi",
//                        "zlo zhi", optional "xy xz yz" tilt line; counts of
//                        bonds, angles, ... must be 0; "# ..." comments
//   Masses               (optional, ignored: sphere masses come from density)
//   Pair Coeffs,
//   PairIJ Coeffs        (optional, skipped)
//   Atoms [# style]      atom style sphere (LAMMPS) or granular (LIGGGHTS):
//                        id type diameter density x y z [ix iy iz]
//   Velocities           (optional) id vx vy vz wx wy wz
// Any other style, section or header keyword is an IoError naming the file
// and line, as is every malformed or truncated line and every inconsistent
// count; the reader never crashes on bad input.
//
// Mapping onto granheat:
//   grains are stored in increasing LAMMPS id (index == Particles::id; the
//   LAMMPS ids are kept in LammpsData::lammps_id);
//   mass m = rho pi d^3 / 6 and inertia m d^2 / 10 (Particles::add), which
//   is also how LAMMPS derives them for atom style sphere;
//   positions are shifted by -(xlo, ylo, zlo) and wrapped into [0, L) with
//   the Lees-Edwards rule; the tilt xy is the Lees-Edwards shear offset (the
//   image one box up sits at x + xy: LAMMPS's triclinic convention is the
//   granheat one, PHYSICS.md 2). xz and yz tilts have no Lees-Edwards
//   counterpart and are refused unless zero. Image flags are read and
//   checked but not used (granheat keeps positions wrapped).
#include <cstdint>
#include <iosfwd>
#include <string>
#include <vector>

#include "granheat/cell/lees_edwards_cell.hpp"
#include "granheat/core/types.hpp"
#include "granheat/state/particles.hpp"

namespace granheat {

struct LammpsDataOptions {
  Real conductivity = 1.0;   // ks given to every grain
  Real heat_capacity = 1.0;  // c_p per unit mass given to every grain
};

struct LammpsData {
  Particles particles;         // lab-frame velocities from the Velocities section (else at rest)
  LeesEdwardsCell cell;        // lengths xhi - xlo, ...; shear offset = xy (wrapped), shear rate 0
  Vec3 origin = Vec3::Zero();  // (xlo, ylo, zlo) subtracted from the positions
  Real tilt_xy = 0.0;          // as read (before wrapping into [0, Lx))
  std::string title;           // first line
  std::string atom_style;      // from "Atoms # style"; empty if the file does not say
  std::int64_t atom_types = 0;
  std::vector<std::int64_t> lammps_id;  // LAMMPS id of each grain (increasing)
  std::vector<int> type;                // LAMMPS atom type of each grain
  std::vector<long> line;               // line of each grain's row in the Atoms section (for messages)
  bool has_velocities = false;
  bool triclinic = false;  // the file had a tilt line
};

// Parses the file at `path`. Throws IoError("path:line: what") on any problem.
LammpsData read_lammps_data(const std::string& path, const LammpsDataOptions& options = {});
// Same, from a stream; `source` names it in messages.
LammpsData parse_lammps_data(std::istream& in, const std::string& source, const LammpsDataOptions& options = {});

// Writes grains and cell as a LAMMPS data file (atom style sphere, box from
// 0, tilt line xy = shear offset wrapped into [-Lx/2, Lx/2], positions
// shifted by whole Lx into the tilted box, Velocities section), which
// LAMMPS, LIGGGHTS (for a zero offset) and read_lammps_data read back.
// Written to PATH.tmp and renamed when complete; IoError if it cannot be.
void write_lammps_data(const std::string& path, const Particles& particles, const LeesEdwardsCell& cell,
                       const std::string& title = "granheat packing");

// One frame of a LAMMPS text dump: the grains, the cell, and a temperature
// per grain (index order of `particles`; empty: 0).
struct DumpFrame {
  long timestep = 0;
  const Particles* particles = nullptr;
  LeesEdwardsCell cell;
  std::vector<Real> temperature;
};

// Writes the frames as a LAMMPS dump (as OVITO, ParaView and read_dump read
// it): triclinic "ITEM: BOX BOUNDS xy xz yz pp pp pp" whose xy is the shear
// offset, columns id type x y z vx vy vz radius omegax omegay omegaz
// temperature. Written to PATH.tmp and renamed when complete.
void write_lammps_dump(const std::string& path, const std::vector<DumpFrame>& frames);

}  // namespace granheat
