#include "granheat/app/checkpoint.hpp"

#include <cstdio>
#include <filesystem>
#include <limits>

#include "granheat/core/error.hpp"

namespace granheat {

namespace {

std::vector<double> flatten(const std::vector<Vec3>& v) {
  std::vector<double> out;
  out.reserve(3 * v.size());
  for (const Vec3& x : v) out.insert(out.end(), {x.x(), x.y(), x.z()});
  return out;
}

std::vector<Vec3> unflatten(const std::vector<double>& a, std::size_t n, const std::string& what) {
  if (a.size() != 3 * n)
    throw IoError("checkpoint: " + what + " holds " + std::to_string(a.size()) + " values, expected " +
                  std::to_string(3 * n));
  std::vector<Vec3> v(n);
  for (std::size_t i = 0; i < n; ++i) v[i] = Vec3(a[3 * i], a[3 * i + 1], a[3 * i + 2]);
  return v;
}

void write_vec3(io::Hdf5File& f, const std::string& path, const std::vector<Vec3>& v) {
  f.write_dataset(path, flatten(v), {static_cast<std::uint64_t>(v.size()), 3});
}
void write_reals(io::Hdf5File& f, const std::string& path, const std::vector<Real>& v) {
  f.write_dataset(path, v, {static_cast<std::uint64_t>(v.size())});
}
template <class Int>
void write_ints(io::Hdf5File& f, const std::string& path, const std::vector<Int>& v) {
  const std::vector<std::int64_t> w(v.begin(), v.end());
  f.write_dataset(path, w, {static_cast<std::uint64_t>(w.size())});
}
std::vector<Real> read_reals(const io::Hdf5File& f, const std::string& path, std::size_t n) {
  std::vector<Real> v = f.read_double(path);
  if (v.size() != n)
    throw IoError("checkpoint: " + path + " holds " + std::to_string(v.size()) + " values, expected " +
                  std::to_string(n));
  return v;
}
template <class Int>
std::vector<Int> read_ints(const io::Hdf5File& f, const std::string& path, std::size_t n, std::int64_t max) {
  const std::vector<std::int64_t> w = f.read_int(path);
  if (w.size() != n)
    throw IoError("checkpoint: " + path + " holds " + std::to_string(w.size()) + " values, expected " +
                  std::to_string(n));
  for (const std::int64_t x : w)
    if (x < 0 || x > max) throw IoError("checkpoint: " + path + " holds the out-of-range value " + std::to_string(x));
  return std::vector<Int>(w.begin(), w.end());
}

Particles read_particles(const io::Hdf5File& f, const std::string& g) {
  std::vector<std::uint64_t> shape;
  const std::vector<double> d = f.read_double(g + "/diameter", &shape);
  const std::size_t n = d.size();
  if (n == 0) throw IoError("checkpoint: no grains in " + g);
  Particles p;
  p.diameter = d;
  p.id = read_ints<Index>(f, g + "/id", n, std::numeric_limits<Index>::max());
  p.position = unflatten(f.read_double(g + "/position"), n, "position");
  p.velocity = unflatten(f.read_double(g + "/velocity"), n, "velocity");
  p.angular_velocity = unflatten(f.read_double(g + "/angular_velocity"), n, "angular_velocity");
  p.force = unflatten(f.read_double(g + "/force"), n, "force");
  p.torque = unflatten(f.read_double(g + "/torque"), n, "torque");
  p.mass = read_reals(f, g + "/mass", n);
  p.inertia = read_reals(f, g + "/inertia", n);
  p.conductivity = read_reals(f, g + "/conductivity", n);
  p.heat_capacity = read_reals(f, g + "/heat_capacity", n);
  return p;
}

LeesEdwardsCell read_cell(const io::Hdf5File& f, const std::string& g) {
  const auto l = unflatten(f.read_double(g + "/lengths"), 1, "lengths");
  const auto rate = unflatten(f.read_double(g + "/length_rate"), 1, "length_rate");
  LeesEdwardsCell cell(l[0], f.read_attribute_double(g, "shear_rate"));
  cell.set_shear_offset(f.read_attribute_double(g, "shear_offset"));
  cell.set_length_rate(rate[0]);
  return cell;
}

}  // namespace

void Simulation::save_state(io::Hdf5File& f, const std::string& g) const {
  const Particles& p = particles_;
  const std::string pg = g + "/particles";
  write_ints(f, pg + "/id", p.id);
  write_vec3(f, pg + "/position", p.position);
  write_vec3(f, pg + "/velocity", p.velocity);
  write_vec3(f, pg + "/angular_velocity", p.angular_velocity);
  write_vec3(f, pg + "/force", p.force);
  write_vec3(f, pg + "/torque", p.torque);
  write_reals(f, pg + "/diameter", p.diameter);
  write_reals(f, pg + "/mass", p.mass);
  write_reals(f, pg + "/inertia", p.inertia);
  write_reals(f, pg + "/conductivity", p.conductivity);
  write_reals(f, pg + "/heat_capacity", p.heat_capacity);

  const std::string cg = g + "/cell";
  write_vec3(f, cg + "/lengths", {cell_.lengths()});
  write_vec3(f, cg + "/length_rate", {cell_.length_rate()});
  f.set_attribute(cg, "shear_offset", cell_.shear_offset());
  f.set_attribute(cg, "shear_rate", cell_.shear_rate());

  const std::string tg = g + "/contacts";
  write_ints(f, tg + "/first", table_.first);
  write_ints(f, tg + "/second", table_.second);
  write_vec3(f, tg + "/tangential_displacement", table_.tangential_displacement);
  write_vec3(f, tg + "/rolling_angle", table_.rolling_angle);
  write_reals(f, tg + "/twist_angle", table_.twist_angle);
  write_reals(f, tg + "/contact_radius", table_.contact_radius);

  f.set_attribute(g, "phase", static_cast<std::int64_t>(phase_));
  f.set_attribute(g, "time_step", dt_);
  f.set_attribute(g, "time", time_);
  f.set_attribute(g, "strain", strain_);
  f.set_attribute(g, "steps", static_cast<std::int64_t>(steps_));
  f.set_attribute(g, "last_sort_step", static_cast<std::int64_t>(last_sort_step_));
  f.set_attribute(g, "total_shear_displacement", total_shear_displacement_);
  f.set_attribute(g, "compression_rate", compression_rate_);
  f.set_attribute(g, "last_sigma_yy", last_sigma_yy_);
  f.set_attribute(g, "last_pressure", last_pressure_);
  f.set_attribute(g, "control_mass", control_.mass);
  f.set_attribute(g, "control_stiffness", control_.stiffness);
  f.set_attribute(g, "external_work", external_work_);
  f.set_attribute(g, "heat_generated", heat_generated_);
  f.set_attribute(g, "last_power", last_power_);
  f.set_attribute(g, "has_last_power", static_cast<std::int64_t>(has_last_power_ ? 1 : 0));

  if (thermal_integrator_) {
    const std::string hg = g + "/thermal";
    write_vec3(f, hg + "/gradient", thermal_.gradient);
    write_reals(f, hg + "/theta", thermal_.theta);
    write_reals(f, hg + "/capacity", thermal_.capacity);
    write_reals(f, hg + "/source", thermal_.source);
    write_ints(f, hg + "/fixed", thermal_.fixed);
    write_reals(f, hg + "/ambient_conductance", thermal_.ambient_conductance);
    f.set_attribute(hg, "ambient_temperature", thermal_.ambient_temperature);
    write_reals(f, hg + "/heat_deposit", heat_deposit_);
    if (!reference_diameter_.empty()) write_reals(f, hg + "/reference_diameter", reference_diameter_);
  }
}

void Simulation::restore_state(const io::Hdf5File& f, const std::string& g) {
  const std::size_t n = particles_.size();
  Particles saved = read_particles(f, g + "/particles");
  if (saved.size() != n) throw IoError("checkpoint: grain count differs from the simulation's");
  particles_ = std::move(saved);
  cell_ = read_cell(f, g + "/cell");

  const std::string tg = g + "/contacts";
  const std::size_t m = f.read_int(tg + "/first").size();
  const auto max_index = static_cast<std::int64_t>(n) - 1;
  table_.first = read_ints<Index>(f, tg + "/first", m, max_index);
  table_.second = read_ints<Index>(f, tg + "/second", m, max_index);
  table_.tangential_displacement = unflatten(f.read_double(tg + "/tangential_displacement"), m, "history");
  table_.rolling_angle = unflatten(f.read_double(tg + "/rolling_angle"), m, "history");
  table_.twist_angle = read_reals(f, tg + "/twist_angle", m);
  table_.contact_radius = read_reals(f, tg + "/contact_radius", m);

  const std::int64_t phase = f.read_attribute_int(g, "phase");
  if (phase < 0 || phase > static_cast<std::int64_t>(SimulationPhase::Shear))
    throw IoError("checkpoint: unknown phase " + std::to_string(phase));
  phase_ = static_cast<SimulationPhase>(phase);
  dt_ = f.read_attribute_double(g, "time_step");
  time_ = f.read_attribute_double(g, "time");
  strain_ = f.read_attribute_double(g, "strain");
  steps_ = static_cast<long>(f.read_attribute_int(g, "steps"));
  // (checkpoints from before the re-sorting: count from the restored step)
  last_sort_step_ =
      f.has_attribute(g, "last_sort_step") ? static_cast<long>(f.read_attribute_int(g, "last_sort_step")) : steps_;
  total_shear_displacement_ = f.read_attribute_double(g, "total_shear_displacement");
  compression_rate_ = f.read_attribute_double(g, "compression_rate");
  last_sigma_yy_ = f.read_attribute_double(g, "last_sigma_yy");
  last_pressure_ = f.read_attribute_double(g, "last_pressure");
  control_.mass = f.read_attribute_double(g, "control_mass");
  control_.stiffness = f.read_attribute_double(g, "control_stiffness");
  external_work_ = f.read_attribute_double(g, "external_work");
  heat_generated_ = f.read_attribute_double(g, "heat_generated");
  last_power_ = f.read_attribute_double(g, "last_power");
  has_last_power_ = f.read_attribute_int(g, "has_last_power") != 0;

  const std::string hg = g + "/thermal";
  if (thermal_integrator_ != nullptr) {
    if (!f.exists(hg)) throw IoError("checkpoint: no thermal state, but the config enables the thermal model");
    thermal_.gradient = unflatten(f.read_double(hg + "/gradient"), thermal_.fields(), "gradient");
    thermal_.theta = read_reals(f, hg + "/theta", thermal_.fields() * n);
    thermal_.capacity = read_reals(f, hg + "/capacity", n);
    thermal_.source = read_reals(f, hg + "/source", n);
    thermal_.fixed = read_ints<char>(f, hg + "/fixed", n, 1);
    thermal_.ambient_conductance = read_reals(f, hg + "/ambient_conductance", n);
    thermal_.ambient_temperature = f.read_attribute_double(hg, "ambient_temperature");
    local_terms_known_ = false;
    heat_deposit_ = read_reals(f, hg + "/heat_deposit", n);
    if (!reference_diameter_.empty()) {
      reference_diameter_ = read_reals(f, hg + "/reference_diameter", n);
      diameters_changed_ = true;
    }
  }
  // The neighbour list is rebuilt: the merge keeps the history of every pair
  // in contact, and pairs not in contact carry none, so the forces (summed
  // in the same sorted pair order) continue bitwise.
  rebuild_neighbors();
  network_current_ = false;  // recomputed from the restored positions when needed
}

std::string checkpoint_path_for(const std::string& output) { return output + ".ckpt.h5"; }

void write_checkpoint(const std::string& checkpoint, const Simulation& sim, const std::string& output,
                      const RunProgress& progress) {
  const std::string tmp = checkpoint + ".tmp";
  {
    io::Hdf5File f = io::Hdf5File::create(tmp);
    f.set_attribute("/", "granheat_version", std::string(GRANHEAT_VERSION));
    f.set_attribute("/", "config", config_to_toml(sim.config()));
    f.set_attribute("/", "output", output);
    f.set_attribute("/", "shear_step", static_cast<std::int64_t>(progress.shear_step));
    f.set_attribute("/", "rows", static_cast<std::int64_t>(progress.rows));
    f.set_attribute("/", "snapshots", static_cast<std::int64_t>(progress.snapshots));
    f.set_attribute("/", "wall_seconds", progress.wall_seconds);
    sim.save_state(f, "/state");
    f.flush();
  }
  std::error_code ec;
  std::filesystem::rename(tmp, checkpoint, ec);
  if (ec) throw IoError("cannot move checkpoint '" + tmp + "' to '" + checkpoint + "': " + ec.message());
}

CheckpointHeader read_checkpoint_header(const std::string& path) {
  const io::Hdf5File f = io::Hdf5File::open_read(path);
  CheckpointHeader h;
  h.config = parse_config(f.read_attribute_string("/", "config"), {}, path + ":config");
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
  Simulation sim(config, read_particles(f, "/state/particles"), read_cell(f, "/state/cell"));
  sim.restore_state(f, "/state");
  return sim;
}

}  // namespace granheat
