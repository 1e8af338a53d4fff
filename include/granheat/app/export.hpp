#pragma once
// granheat export: snapshots of a granheat output as LAMMPS files, for
// OVITO / ParaView (a dump) or LAMMPS itself (a data file).
#include <optional>
#include <ostream>
#include <string>
#include <vector>

namespace granheat {

enum class ExportFormat { LammpsDump, LammpsData };

// "lammps-dump" | "lammps-data"; anything else is a ConfigError naming --format.
ExportFormat export_format(const std::string& name);

struct ExportOptions {
  std::string input;  // the granheat output (HDF5)
  ExportFormat format = ExportFormat::LammpsDump;
  std::optional<long> snapshot;  // /snapshots/NNNNNN; none: the last one
  bool all = false;              // every snapshot: one dump of all frames, or one data file each
  std::string output;            // empty: the input's name with .dump / .data
};

// Writes the file(s) and returns their paths. IoError (naming the file or the
// snapshot) for a missing snapshot, a file that is not a granheat output or
// an unwritable path; nothing is written then (each file goes to a
// temporary name first).
std::vector<std::string> export_snapshots(const ExportOptions& options, std::ostream& log);

}  // namespace granheat
