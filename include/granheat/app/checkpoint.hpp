#pragma once
// Checkpoints: everything needed to continue a run bitwise (HDF5, written
// beside the output as OUT.h5.ckpt.h5). A checkpoint holds
//   /             attrs format_version, config (resolved TOML), config_hash
//                 (scenario/config_hash.hpp), output (absolute path of the
//                 run's output), shear_step, rows, snapshots, wall_seconds
//   /state/...    Simulation::save_state (grains, cell, contact history,
//                 temperatures, clocks)
// It is written to a temporary file and renamed over the old one, so a run
// killed while checkpointing still has its previous checkpoint. Its datasets
// carry Fletcher-32 checksums and every restored number must be finite: a
// damaged checkpoint is an IoError naming the dataset, never a run.
#include <string>

#include "granheat/app/simulation.hpp"
#include "granheat/scenario/config.hpp"

namespace granheat {

// Where the driver is in the shear phase.
struct RunProgress {
  long shear_step = 0;  // shear steps done
  long rows = 0;        // timeseries rows written
  long snapshots = 0;   // snapshots written
  // Wall clock of the run so far (preparation and shear, over every
  // segment of a resumed run), at the checkpoint.
  double wall_seconds = 0.0;
};

struct CheckpointHeader {
  Config config;
  std::string config_text;  // as stored
  std::string config_hash;  // checked against config
  std::string output;
  RunProgress progress;
};

std::string checkpoint_path_for(const std::string& output);

void write_checkpoint(const std::string& checkpoint, const Simulation& sim, const std::string& output,
                      const RunProgress& progress);
// Reads the header (config, output path, progress) of a checkpoint; an
// older format or a config that does not match its hash is an IoError.
CheckpointHeader read_checkpoint_header(const std::string& path);
// Rebuilds the simulation stored in a checkpoint.
Simulation load_checkpoint_simulation(const std::string& path, const Config& config);

}  // namespace granheat
