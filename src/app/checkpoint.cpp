#include "granheat/app/checkpoint.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>

#include "granheat/core/error.hpp"
#include "granheat/io/file_lock.hpp"
#include "granheat/scenario/config_hash.hpp"

namespace granheat {

namespace {

// The two sides of the checkpoint's field lists (Particles::fields,
// ContactTable::fields, ThermalState::state_fields, Simulation::state_fields):
// arrays are datasets (Vec3 arrays as rows of 3, integers as int64), scalars
// attributes of the group.
struct Writer {
  io::Hdf5File& f;
  std::string group;

  [[nodiscard]] std::string path(const char* name) const { return group + "/" + name; }
  [[nodiscard]] Writer sub(const char* name) const { return {f, path(name)}; }
  void array(const char* name, const std::vector<Vec3>& v, std::size_t /*count*/) {
    std::vector<double> flat;
    flat.reserve(3 * v.size());
    for (const Vec3& x : v) flat.insert(flat.end(), {x.x(), x.y(), x.z()});
    f.write_dataset(path(name), flat, {static_cast<std::uint64_t>(v.size()), 3}, io::Checksum::fletcher32);
  }
  void array(const char* name, const std::vector<Real>& v, std::size_t /*count*/) {
    f.write_dataset(path(name), v, {static_cast<std::uint64_t>(v.size())}, io::Checksum::fletcher32);
  }
  template <class Int>
  void array(const char* name, const std::vector<Int>& v, std::size_t /*count*/, std::int64_t /*max*/ = 0) {
    const std::vector<std::int64_t> w(v.begin(), v.end());
    f.write_dataset(path(name), w, {static_cast<std::uint64_t>(w.size())}, io::Checksum::fletcher32);
  }
  void scalar(const char* name, const Vec3& v) { array(name, std::vector<Vec3>{v}, 1); }
  void scalar(const char* name, Real x) { f.set_attribute(group, name, x); }
  void scalar(const char* name, long x) { f.set_attribute(group, name, static_cast<std::int64_t>(x)); }
  void scalar_or(const char* name, long x, long /*absent*/) { scalar(name, x); }
  void scalar(const char* name, bool x) { f.set_attribute(group, name, static_cast<std::int64_t>(x ? 1 : 0)); }
  void scalar(const char* name, SimulationPhase x) { f.set_attribute(group, name, static_cast<std::int64_t>(x)); }
};

struct Reader {
  const io::Hdf5File& f;
  std::string group;

  [[nodiscard]] std::string path(const char* name) const { return group + "/" + name; }
  [[nodiscard]] Reader sub(const char* name) const { return {f, path(name)}; }
  // Every restored number is finite: a NaN or infinity in a checkpoint is
  // damage (a run never checkpoints one), and restoring it would surface
  // later as a blow-up blamed on the time step.
  [[nodiscard]] std::vector<double> values(const char* name, std::size_t count) const {
    std::vector<double> v = f.read_double(path(name));
    if (v.size() != count)
      throw IoError("checkpoint: " + path(name) + " holds " + std::to_string(v.size()) + " values, expected " +
                    std::to_string(count));
    for (std::size_t k = 0; k < v.size(); ++k)
      if (!std::isfinite(v[k]))
        throw IoError("checkpoint '" + f.path() + "' is corrupt: dataset '" + path(name) +
                      "' holds the non-finite value " + std::to_string(v[k]) + " at index " + std::to_string(k));
    return v;
  }
  [[nodiscard]] double finite_attribute(const char* name) const {
    const double x = f.read_attribute_double(group, name);
    if (!std::isfinite(x))
      throw IoError("checkpoint '" + f.path() + "' is corrupt: attribute '" + name + "' of '" + group +
                    "' is the non-finite value " + std::to_string(x));
    return x;
  }
  void array(const char* name, std::vector<Vec3>& v, std::size_t count) const {
    const std::vector<double> a = values(name, 3 * count);
    v.resize(count);
    for (std::size_t i = 0; i < count; ++i) v[i] = Vec3(a[3 * i], a[3 * i + 1], a[3 * i + 2]);
  }
  void array(const char* name, std::vector<Real>& v, std::size_t count) const { v = values(name, count); }
  template <class Int>
  void array(const char* name, std::vector<Int>& v, std::size_t count,
             std::int64_t max = std::numeric_limits<Int>::max()) const {
    const std::vector<std::int64_t> w = f.read_int(path(name));
    if (w.size() != count)
      throw IoError("checkpoint: " + path(name) + " holds " + std::to_string(w.size()) + " values, expected " +
                    std::to_string(count));
    for (const std::int64_t x : w)
      if (x < 0 || x > max)
        throw IoError("checkpoint: " + path(name) + " holds the out-of-range value " + std::to_string(x));
    v.assign(w.begin(), w.end());
  }
  void scalar(const char* name, Vec3& v) const {
    std::vector<Vec3> one;
    array(name, one, 1);
    v = one[0];
  }
  void scalar(const char* name, Real& x) const { x = finite_attribute(name); }
  void scalar(const char* name, long& x) const { x = static_cast<long>(f.read_attribute_int(group, name)); }
  // absent: the value of a checkpoint written before the attribute existed.
  void scalar_or(const char* name, long& x, long absent) const {
    x = f.has_attribute(group, name) ? static_cast<long>(f.read_attribute_int(group, name)) : absent;
  }
  void scalar(const char* name, bool& x) const { x = f.read_attribute_int(group, name) != 0; }
  void scalar(const char* name, SimulationPhase& x) const {
    const std::int64_t phase = f.read_attribute_int(group, name);
    if (phase < 0 || phase > static_cast<std::int64_t>(SimulationPhase::Shear))
      throw IoError("checkpoint: unknown phase " + std::to_string(phase));
    x = static_cast<SimulationPhase>(phase);
  }
};

// The cell's state (LeesEdwardsCell keeps its own invariants: it is read
// into this and built from it).
struct CellState {
  Vec3 lengths = Vec3::Ones(), length_rate = Vec3::Zero();
  Real shear_offset = 0.0, shear_rate = 0.0;

  template <class Self, class Fields>
  static void fields(Self& c, Fields& f) {
    f.scalar("lengths", c.lengths);
    f.scalar("length_rate", c.length_rate);
    f.scalar("shear_offset", c.shear_offset);
    f.scalar("shear_rate", c.shear_rate);
  }
  static CellState of(const LeesEdwardsCell& cell) {
    return {cell.lengths(), cell.length_rate(), cell.shear_offset(), cell.shear_rate()};
  }
  [[nodiscard]] LeesEdwardsCell cell() const {
    LeesEdwardsCell cell(lengths, shear_rate);
    cell.set_shear_offset(shear_offset);
    cell.set_length_rate(length_rate);
    return cell;
  }
};

Particles read_particles(const io::Hdf5File& f, const std::string& g) {
  const std::size_t n = f.read_double(g + "/diameter").size();
  if (n == 0) throw IoError("checkpoint: no grains in " + g);
  Particles p;
  Reader in{f, g};
  Particles::fields(p, in, n);
  return p;
}

LeesEdwardsCell read_cell(const io::Hdf5File& f, const std::string& g) {
  CellState c;
  Reader in{f, g};
  CellState::fields(c, in);
  return c.cell();
}

}  // namespace

// Everything a restored simulation needs to continue bitwise, listed once.
template <class Self, class Fields>
void Simulation::state_fields(Self& self, Fields& f) {
  f.scalar("phase", self.phase_);
  f.scalar("time_step", self.dt_);
  f.scalar("time", self.time_);
  f.scalar("strain", self.strain_);
  f.scalar("steps", self.steps_);
  f.scalar_or("last_sort_step", self.last_sort_step_, self.steps_);  // (absent: counted from the restored step)
  f.scalar("total_shear_displacement", self.total_shear_displacement_);
  f.scalar("compression_rate", self.compression_rate_);
  f.scalar("last_sigma_yy", self.last_sigma_yy_);
  f.scalar("last_pressure", self.last_pressure_);
  f.scalar("control_mass", self.control_.mass);
  f.scalar("control_stiffness", self.control_.stiffness);
  f.scalar("external_work", self.budget_.external_work);
  f.scalar("heat_generated", self.budget_.heat_generated);
  f.scalar("last_power", self.budget_.last_power);
  f.scalar("has_last_power", self.budget_.has_last_power);
  if (!self.thermal_.enabled()) return;
  auto thermal_fields = f.sub("thermal");
  ThermalState::state_fields(self.thermal_.state(), thermal_fields);
  const std::size_t n = self.particles_.size();
  thermal_fields.array("heat_deposit", self.heating_.heat_deposit(), n);
  if (!self.thermal_.reference_diameter().empty())
    thermal_fields.array("reference_diameter", self.thermal_.reference_diameter(), n);
}

void Simulation::save_state(io::Hdf5File& f, const std::string& g) const {
  Writer out{f, g};
  auto particle_fields = out.sub("particles");
  Particles::fields(particles_, particle_fields, particles_.size());
  const CellState cell_state = CellState::of(cell_);
  auto cell_fields = out.sub("cell");
  CellState::fields(cell_state, cell_fields);
  auto contact_fields = out.sub("contacts");
  ContactTable::fields(table_, contact_fields, table_.size(), particles_.size());
  state_fields(*this, out);
}

void Simulation::restore_state(const io::Hdf5File& f, const std::string& g) {
  const std::size_t n = particles_.size();
  Particles saved = read_particles(f, g + "/particles");
  if (saved.size() != n) throw IoError("checkpoint: grain count differs from the simulation's");
  particles_ = std::move(saved);
  cell_ = read_cell(f, g + "/cell");
  const Reader in{f, g};
  const Reader contact_fields = in.sub("contacts");
  ContactTable::fields(table_, contact_fields, f.read_int(g + "/contacts/first").size(), n);
  if (thermal_.enabled() && !f.exists(g + "/thermal"))
    throw IoError("checkpoint: no thermal state, but the config enables the thermal model");
  state_fields(*this, in);
  thermal_.invalidate_local_terms();
  if (!thermal_.reference_diameter().empty()) diameters_changed_ = true;
  // The neighbour list is rebuilt: the merge keeps the history of every pair
  // in contact, and pairs not in contact carry none, so the forces (summed
  // in the same sorted pair order) continue bitwise.
  rebuild_neighbors();
  thermal_.recorded(false);  // recomputed from the restored positions when needed
}

namespace {

// The layout this code writes and reads. 2: checksummed datasets, the
// config hash, the output's absolute path.
constexpr std::int64_t kCheckpointFormat = 2;

// The absolute path of the output, so that a restart from another working
// directory continues the same file.
std::string absolute_output(const std::string& output) {
  std::error_code ec;
  const std::filesystem::path p = std::filesystem::weakly_canonical(std::filesystem::absolute(output), ec);
  return ec ? std::filesystem::absolute(output).lexically_normal().string() : p.string();
}

}  // namespace

std::string checkpoint_path_for(const std::string& output) { return output + ".ckpt.h5"; }

void write_checkpoint(const std::string& checkpoint, const Simulation& sim, const std::string& output,
                      const RunProgress& progress) {
  const std::string tmp = checkpoint + ".tmp";
  // The output's lock covers its checkpoint (a run holds it already: this
  // shares it; another process's run on the same output makes this fail).
  // cppcheck-suppress unreadVariable ; held until the checkpoint is in place (RAII)
  const io::FileLock lock = io::FileLock::acquire(io::output_lock_path(output), "output '" + output + "'");
  try {
    io::Hdf5File f = io::Hdf5File::create(tmp);
    f.set_attribute("/", "granheat_version", std::string(GRANHEAT_VERSION));
    f.set_attribute("/", "format_version", kCheckpointFormat);
    f.set_attribute("/", "config", config_to_toml(sim.config()));
    f.set_attribute("/", "config_hash", config_hash(sim.config()));
    f.set_attribute("/", "output", absolute_output(output));
    f.set_attribute("/", "shear_step", static_cast<std::int64_t>(progress.shear_step));
    f.set_attribute("/", "rows", static_cast<std::int64_t>(progress.rows));
    f.set_attribute("/", "snapshots", static_cast<std::int64_t>(progress.snapshots));
    f.set_attribute("/", "wall_seconds", progress.wall_seconds);
    sim.save_state(f, "/state");
    f.close();
  } catch (const Error& e) {
    // (A full disk, say.) The previous checkpoint stays; the partial one
    // goes, which also gives its space back to the output's last writes.
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
    throw IoError("cannot write the checkpoint '" + checkpoint + "' (the previous one is kept): " + e.what());
  }
  std::error_code ec;
  std::filesystem::rename(tmp, checkpoint, ec);
  if (ec) throw IoError("cannot move checkpoint '" + tmp + "' to '" + checkpoint + "': " + ec.message());
}

CheckpointHeader read_checkpoint_header(const std::string& path) {
  const io::Hdf5File f = io::Hdf5File::open_read(path);
  const std::int64_t format = f.has_attribute("/", "format_version") ? f.read_attribute_int("/", "format_version") : 1;
  if (format != kCheckpointFormat)
    throw IoError("checkpoint '" + path + "' has format version " + std::to_string(format) + " (this granheat reads " +
                  std::to_string(kCheckpointFormat) +
                  "): it cannot be continued; run again (granheat run ... --overwrite)");
  CheckpointHeader h;
  h.config_text = f.read_attribute_string("/", "config");
  h.config = parse_config(h.config_text, {}, path + ":config");
  h.config_hash = f.read_attribute_string("/", "config_hash");
  if (h.config_hash != config_hash(h.config))
    throw IoError("checkpoint '" + path + "' is corrupt: its config does not match its config_hash");
  h.output = f.read_attribute_string("/", "output");
  h.progress.shear_step = static_cast<long>(f.read_attribute_int("/", "shear_step"));
  h.progress.rows = static_cast<long>(f.read_attribute_int("/", "rows"));
  h.progress.snapshots = static_cast<long>(f.read_attribute_int("/", "snapshots"));
  // (Checkpoints before 2026-12-14 have no wall clock: the resumed run then counts its own.)
  if (f.has_attribute("/", "wall_seconds")) h.progress.wall_seconds = f.read_attribute_double("/", "wall_seconds");
  if (h.progress.shear_step < 0 || h.progress.rows < 0 || h.progress.snapshots < 0 || !(h.progress.wall_seconds >= 0.0))
    throw IoError("checkpoint '" + path + "': negative progress counters or wall clock");
  return h;
}

Simulation load_checkpoint_simulation(const std::string& path, const Config& config) {
  const io::Hdf5File f = io::Hdf5File::open_read(path);
  try {
    Simulation sim(config, read_particles(f, "/state/particles"), read_cell(f, "/state/cell"));
    sim.restore_state(f, "/state");
    return sim;
  } catch (const IoError& e) {  // a checksum or finiteness failure, a missing or misshapen dataset
    const std::string what = e.what();
    if (what.rfind("checkpoint '", 0) == 0) throw;
    throw IoError("checkpoint '" + path + "' is corrupt: " + what);
  }
}

}  // namespace granheat
