// granheat export (export.hpp).
#include "granheat/app/export.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <numbers>

#include "granheat/core/error.hpp"
#include "granheat/io/hdf5_file.hpp"
#include "granheat/io/lammps_data.hpp"
#include "granheat/scenario/config.hpp"

namespace granheat {

namespace {

struct Snapshot {
  std::string name;  // NNNNNN
  long timestep = 0;
  Particles particles;
  LeesEdwardsCell cell;
  std::vector<Real> temperature;  // the first field's, per row; empty without the thermal model
};

std::vector<Vec3> vectors(const std::vector<double>& flat) {
  std::vector<Vec3> out(flat.size() / 3);
  for (std::size_t i = 0; i < out.size(); ++i) out[i] = Vec3(flat[3 * i], flat[3 * i + 1], flat[3 * i + 2]);
  return out;
}

// The output's snapshot names, checked to be a granheat output's.
std::vector<std::string> snapshot_names(const io::Hdf5File& file) {
  if (!file.exists("/snapshots") || !file.has_attribute("/", "config"))
    throw IoError(file.path() + ": not a granheat output (no /snapshots group or config attribute)");
  return file.list_children("/snapshots");
}

Snapshot read_snapshot(const io::Hdf5File& file, const std::string& name, double density, double time_step) {
  const std::string g = "/snapshots/" + name;
  Snapshot s;
  s.name = name;
  try {
    const std::vector<std::int64_t> ids = file.read_int(g + "/ids");
    const std::vector<double> diameters = file.read_double(g + "/diameters");
    const std::vector<Vec3> x = vectors(file.read_double(g + "/positions"));
    const std::vector<Vec3> v = vectors(file.read_double(g + "/velocities"));
    const std::vector<Vec3> w = vectors(file.read_double(g + "/angular_velocities"));
    const std::size_t n = ids.size();
    if (diameters.size() != n || x.size() != n || v.size() != n || w.size() != n)
      throw IoError(file.path() + ": snapshot " + name +
                    ": ids, diameters, positions and velocities disagree in length");
    for (std::size_t i = 0; i < n; ++i) {
      s.particles.add(x[i], diameters[i], density, 1.0, 1.0);
      s.particles.id[i] = static_cast<Index>(ids[i]);
      s.particles.velocity[i] = v[i];
      s.particles.angular_velocity[i] = w[i];
    }
    const Vec3 L(file.read_attribute_double(g, "Lx"), file.read_attribute_double(g, "Ly"),
                 file.read_attribute_double(g, "Lz"));
    s.cell = LeesEdwardsCell(L, 0.0);
    s.cell.set_shear_offset(file.read_attribute_double(g, "shear_offset"));
    const double time = file.read_attribute_double(g, "time");
    s.timestep = time_step > 0 ? std::lround(time / time_step) : 0;
    if (file.exists(g + "/temperature")) {
      std::vector<std::uint64_t> shape;
      const std::vector<double> t = file.read_double(g + "/temperature", &shape);
      const std::size_t fields = shape.size() == 2 ? shape[1] : 1;
      for (std::size_t i = 0; i < n && i * fields < t.size(); ++i) s.temperature.push_back(t[i * fields]);
    }
  } catch (const IoError& e) {
    throw IoError(file.path() + ": snapshot " + name + ": " + e.what());
  }
  return s;
}

std::string default_output(const std::string& input, ExportFormat format) {
  std::filesystem::path p(input);
  p.replace_extension(format == ExportFormat::LammpsDump ? ".dump" : ".data");
  return p.string();
}

// FILE.data -> FILE.NNNNNN.data (one data file per snapshot).
std::string numbered(const std::string& path, const std::string& name) {
  std::filesystem::path p(path);
  const std::string extension = p.extension().string();
  p.replace_extension();
  return p.string() + "." + name + extension;
}

}  // namespace

ExportFormat export_format(const std::string& name) {
  if (name == "lammps-dump") return ExportFormat::LammpsDump;
  if (name == "lammps-data") return ExportFormat::LammpsData;
  throw ConfigError("--format", "unknown format '" + name + "' (formats: lammps-dump, lammps-data)");
}

std::vector<std::string> export_snapshots(const ExportOptions& options, std::ostream& log) {
  const io::Hdf5File file = io::Hdf5File::open_read(options.input);
  const std::vector<std::string> names = snapshot_names(file);
  std::vector<std::string> chosen;
  if (options.all) {
    chosen = names;
  } else if (options.snapshot) {
    char name[32];
    std::snprintf(name, sizeof name, "%06ld", *options.snapshot);
    if (std::find(names.begin(), names.end(), name) == names.end())
      throw IoError(options.input + ": no snapshot " + std::to_string(*options.snapshot) + " (it has " +
                    (names.empty() ? std::string("none")
                                   : std::to_string(names.size()) + ": " + std::to_string(std::stol(names.front())) +
                                         " to " + std::to_string(std::stol(names.back()))) +
                    ")");
    chosen = {name};
  } else {
    if (names.empty()) throw IoError(options.input + ": has no snapshots (output.snapshot_every_strain = 0?)");
    chosen = {names.back()};
  }
  if (chosen.empty()) throw IoError(options.input + ": has no snapshots (output.snapshot_every_strain = 0?)");

  // Masses from the run's material.density (a snapshot stores diameters, not masses).
  const Config config = parse_config(file.read_attribute_string("/", "config"), {}, options.input + ":config");
  const double time_step = file.has_attribute("/", "time_step") ? file.read_attribute_double("/", "time_step") : 0.0;
  const std::string output = options.output.empty() ? default_output(options.input, options.format) : options.output;
  // Every snapshot read before anything is written: a bad one leaves no file.
  std::vector<Snapshot> snapshots;
  snapshots.reserve(chosen.size());
  for (const std::string& name : chosen)
    snapshots.push_back(read_snapshot(file, name, config.material.density, time_step));
  std::vector<std::string> written;
  if (options.format == ExportFormat::LammpsDump) {
    std::vector<DumpFrame> frames;
    frames.reserve(snapshots.size());
    for (const Snapshot& s : snapshots) frames.push_back({s.timestep, &s.particles, s.cell, s.temperature});
    write_lammps_dump(output, frames);
    written.push_back(output);
  } else {
    for (const Snapshot& s : snapshots) {
      const std::string path = options.all ? numbered(output, s.name) : output;
      write_lammps_data(path, s.particles, s.cell, "granheat " + options.input + " snapshot " + s.name);
      written.push_back(path);
    }
  }
  for (const std::string& path : written) log << "wrote " << path << "\n";
  return written;
}

}  // namespace granheat
