#pragma once
// A packing read from a LAMMPS data file (grains.data_file) as the start of
// a run, instead of a generated loose packing (sample.hpp). The file's units
// are the config's; each grain keeps the file's diameter and density (hence
// mass), and its velocities and angular velocities when the file has them;
// conductivity and heat capacity come from [material]. The box is taken as
// periodic in all three directions (a data file does not record the
// boundary), its xy tilt as the Lees-Edwards shear offset.
#include <string>

#include "granheat/cell/lees_edwards_cell.hpp"
#include "granheat/io/lammps_data.hpp"
#include "granheat/scenario/config.hpp"
#include "granheat/state/particles.hpp"

namespace granheat {

// Reads `path` and checks that no two grains overlap by more than
// `max_overlap` times their pair diameter d_ij (grains.max_overlap): an
// IoError names the file, the lines of both atoms and the overlap.
LammpsData read_packing_file(const std::string& path, const MaterialConfig& material, double max_overlap);

// The grains and cell of config.grains.data_file. Its atom count must equal
// grains.count (which parse_config takes from the file when not given).
Particles load_packing(const Config& config, LeesEdwardsCell& cell);

// Largest overlap of any two grains as a fraction of their pair diameter
// d_ij = 2 d_i d_j / (d_i + d_j), and the two grains (indices); 0 and
// {0, 0} when no grains touch.
struct WorstOverlap {
  double fraction = 0;
  std::size_t first = 0, second = 0;
};
WorstOverlap worst_overlap(const Particles& particles, const LeesEdwardsCell& cell);

}  // namespace granheat
