#include "granheat/io/output_schema.hpp"

#include <array>

#include "granheat/core/error.hpp"

namespace granheat::io {

namespace {

using P = SchemaPlace;

// Units, in the config's own unit system.
constexpr std::string_view kLength = "length", kVolume = "length^3", kTime = "time", kRate = "1 / time", kMass = "mass",
                           kStress = "stress (force / length^2)", kForce = "force", kEnergy = "energy",
                           kPower = "energy / time", kVelocity = "length / time", kTemperature = "temperature",
                           kConductivity = "conductivity (energy / (time length temperature))",
                           kConductance = "conductance (energy / (time temperature))",
                           kHeatFlux = "heat flux density (energy / (time length^2))", kOne = "dimensionless",
                           kDegrees = "degrees", kCount = "count", kFlag = "boolean (0 or 1)", kText = "none (text)",
                           kIndex = "none (row index)";

constexpr std::array kSchema = {
    // Root attributes.
    SchemaEntry{P::root_attribute, "granheat_version", "", kText, "version of the granheat that wrote the file"},
    SchemaEntry{P::root_attribute, "config", "", kText, "the fully resolved config of the run, as TOML"},
    SchemaEntry{P::root_attribute, "config_hash", "", kText,
                "identity of the config (output.file and output.compression aside), 16 hex digits"},
    SchemaEntry{P::root_attribute, "unit_system", "", kText, "what the units attributes of this file refer to"},
    SchemaEntry{P::root_attribute, "schema_version", "", kCount,
                "version of this layout; raised when a name changes meaning, shape or units"},
    SchemaEntry{P::root_attribute, "kappa", "", kOne, "stiffness number sigma_yy / E"},
    SchemaEntry{P::root_attribute, "inertial_number", "", kOne, "inertial number I = gamma_dot sqrt(m / (d sigma_yy))"},
    SchemaEntry{P::root_attribute, "normal_stress", "", kStress, "target normal stress sigma_yy"},
    SchemaEntry{P::root_attribute, "shear_rate", "", kRate, "shear rate gamma_dot"},
    SchemaEntry{P::root_attribute, "time_step", "", kTime, "time step of the mechanics"},
    SchemaEntry{P::root_attribute, "contact_time", "", kTime, "Hertz contact time at sigma_yy"},
    SchemaEntry{P::root_attribute, "damping_ratio", "", kOne, "normal damping ratio calibrated to the restitution"},
    SchemaEntry{P::root_attribute, "grain_mass", "", kMass, "mass of a grain of the mean diameter"},
    SchemaEntry{P::root_attribute, "thermal_enabled", "", kFlag, "1 if the grains' temperatures are integrated"},
    SchemaEntry{P::root_attribute, "thermal_integrator", "", kText, "explicit, cvode or steady (thermal only)"},
    SchemaEntry{P::root_attribute, "thermal_time_scale", "", kOne,
                "factor on the heat capacities (thermal.time_scale; thermal only)"},
    SchemaEntry{P::root_attribute, "thermal_fields", "", kCount,
                "F, temperature fields integrated: 1, or 3 with thermal.measure_tensor (thermal only)"},
    SchemaEntry{P::root_attribute, "status", "", kText, "running, complete, interrupted, or failed: REASON"},
    SchemaEntry{P::root_attribute, "preparation_time", "", kTime, "simulated time of the preparation"},
    SchemaEntry{P::root_attribute, "wall_seconds", "", "seconds (wall clock)",
                "wall time of the whole run, summed over restarted segments (at the end)"},
    SchemaEntry{P::root_attribute, "microseconds_per_grain_step", "", "microseconds (wall clock)",
                "wall time per grain and shear step of the last segment (at the end)"},
    SchemaEntry{P::root_attribute, "rows", "", kCount, "time-series rows written (at the end)"},
    SchemaEntry{P::root_attribute, "snapshots", "", kCount, "snapshots written (at the end)"},
    SchemaEntry{P::root_attribute, "row_interval_strain", "", kOne,
                "mean strain between the scheduled time-series rows (sheared runs)"},
    SchemaEntry{P::root_attribute, "row_interval_time", "", kTime,
                "mean time between the scheduled time-series rows (static runs)"},

    // Time series: T rows, one per output.every_strain (F fields, B bins).
    SchemaEntry{P::timeseries, "time", "T", kTime, "time since the start of the shear (or static) run"},
    SchemaEntry{P::timeseries, "strain", "T", kOne, "shear strain"},
    SchemaEntry{P::timeseries, "Lx", "T", kLength, "cell length along the flow direction x"},
    SchemaEntry{P::timeseries, "Ly", "T", kLength, "cell height along the gradient direction y"},
    SchemaEntry{P::timeseries, "Lz", "T", kLength, "cell length along the vorticity direction z"},
    SchemaEntry{P::timeseries, "shear_offset", "T", kLength, "x shift of the Lees-Edwards image above"},
    SchemaEntry{P::timeseries, "volume", "T", kVolume, "cell volume V = Lx Ly Lz"},
    SchemaEntry{P::timeseries, "nu", "T", kOne, "solid fraction"},
    SchemaEntry{P::timeseries, "Z", "T", kOne, "coordination number over all grains"},
    SchemaEntry{P::timeseries, "Z_nonrattler", "T", kOne, "coordination number among non-rattlers"},
    SchemaEntry{P::timeseries, "rattler_fraction", "T", kOne, "share of grains that are rattlers"},
    SchemaEntry{P::timeseries, "contacts", "T", kCount, "contacts"},
    SchemaEntry{P::timeseries, "kinetic_energy", "T", kEnergy, "peculiar translational plus rotational energy"},
    SchemaEntry{P::timeseries, "elastic_energy", "T", kEnergy,
                "energy stored in the normal, tangential, rolling and twist springs"},
    SchemaEntry{P::timeseries, "external_work", "T", kEnergy, "cumulative work of the cell on the grains"},
    SchemaEntry{P::timeseries, "heat_generated", "T", kEnergy, "cumulative energy dissipated at the contacts"},
    SchemaEntry{P::timeseries, "sigma", "T x 3 x 3", kStress, "contact stress sigma_n + sigma_t, compression positive"},
    SchemaEntry{P::timeseries, "sigma_n", "T x 3 x 3", kStress, "normal-force part of the contact stress"},
    SchemaEntry{P::timeseries, "sigma_t", "T x 3 x 3", kStress, "tangential-force part of the contact stress"},
    SchemaEntry{P::timeseries, "sigma_kin", "T x 3 x 3", kStress, "kinetic stress (1/V) sum m v' v'"},
    SchemaEntry{P::timeseries, "k_sum", "T x 3 x 3", kConductivity, "conductance-sum conductivity (1/V) sum H r r"},
    SchemaEntry{P::timeseries, "k1", "T", kConductivity, "major shear-plane eigenvalue of k_sum"},
    SchemaEntry{P::timeseries, "k2", "T", kConductivity, "minor shear-plane eigenvalue of k_sum"},
    SchemaEntry{P::timeseries, "beta_k", "T", kDegrees, "angle of the major axis of k_sum"},
    SchemaEntry{P::timeseries, "sigma1", "T", kStress, "major shear-plane eigenvalue of sigma"},
    SchemaEntry{P::timeseries, "sigma2", "T", kStress, "minor shear-plane eigenvalue of sigma"},
    SchemaEntry{P::timeseries, "beta_sigma", "T", kDegrees, "angle of the major axis of sigma"},
    SchemaEntry{P::timeseries, "sigma_n1", "T", kStress, "major shear-plane eigenvalue of sigma_n"},
    SchemaEntry{P::timeseries, "sigma_n2", "T", kStress, "minor shear-plane eigenvalue of sigma_n"},
    SchemaEntry{P::timeseries, "beta_sigma_n", "T", kDegrees, "angle of the major axis of sigma_n"},
    SchemaEntry{P::timeseries, "q_cond", "T x F x 3", kHeatFlux,
                "conductive heat flux density (1/V) sum_c phi_c r_c of each field (thermal only)"},
    SchemaEntry{P::timeseries, "q_adv", "T x F x 3", kHeatFlux,
                "advective heat flux density (1/V) sum_i C_i theta'_i v'_i of each field, theta' relative to each "
                "floating cluster's mean (docs/model.md; thermal only)"},
    SchemaEntry{P::timeseries, "k_along_gradient", "T x F", kConductivity,
                "-q.G / |G|^2 from the total flux of each field (thermal only)"},
    SchemaEntry{P::timeseries, "k_cond_along_gradient", "T x F", kConductivity,
                "-q.G / |G|^2 from the conductive flux of each field (thermal only)"},
    SchemaEntry{P::timeseries, "mean_temperature", "T x F", kTemperature,
                "mean grain temperature of each field (thermal only)"},
    SchemaEntry{P::timeseries, "temperature_profile", "T x B", kTemperature,
                "mean temperature of field 0 in B bins along y (output.profile_bins)"},
    SchemaEntry{P::timeseries, "k_direct", "T x 3 x 3", kConductivity,
                "direct conductivity from q = -k G, total flux (thermal.measure_tensor)"},
    SchemaEntry{P::timeseries, "k_direct_cond", "T x 3 x 3", kConductivity,
                "direct conductivity from q = -k G, conductive flux (thermal.measure_tensor)"},
    SchemaEntry{P::timeseries, "k_direct1", "T", kConductivity,
                "major shear-plane eigenvalue of the symmetric part of k_direct"},
    SchemaEntry{P::timeseries, "k_direct2", "T", kConductivity,
                "minor shear-plane eigenvalue of the symmetric part of k_direct"},
    SchemaEntry{P::timeseries, "beta_k_direct", "T", kDegrees, "angle of the major axis of k_direct"},

    // Snapshots: N grains in id order, M contacts.
    SchemaEntry{P::snapshot_attribute, "time", "", kTime, "time of the snapshot"},
    SchemaEntry{P::snapshot_attribute, "strain", "", kOne, "shear strain of the snapshot"},
    SchemaEntry{P::snapshot_attribute, "Lx", "", kLength, "cell length along x"},
    SchemaEntry{P::snapshot_attribute, "Ly", "", kLength, "cell height along y"},
    SchemaEntry{P::snapshot_attribute, "Lz", "", kLength, "cell length along z"},
    SchemaEntry{P::snapshot_attribute, "shear_offset", "", kLength, "x shift of the Lees-Edwards image above"},
    SchemaEntry{P::snapshot, "ids", "N", "none (grain id)", "grain ids; row k is the same grain in every snapshot"},
    SchemaEntry{P::snapshot, "positions", "N x 3", kLength, "grain centres, in [0, L) along each axis"},
    SchemaEntry{P::snapshot, "velocities", "N x 3", kVelocity, "grain velocities, lab frame (mean flow included)"},
    SchemaEntry{P::snapshot, "angular_velocities", "N x 3", kRate, "grain angular velocities"},
    SchemaEntry{P::snapshot, "diameters", "N", kLength, "grain diameters"},
    SchemaEntry{P::snapshot, "sigma", "3 x 3", kStress, "contact stress at this instant"},
    SchemaEntry{P::snapshot, "sigma_kin", "3 x 3", kStress, "kinetic stress at this instant"},
    SchemaEntry{P::snapshot, "k_sum", "3 x 3", kConductivity, "conductance-sum conductivity at this instant"},
    SchemaEntry{P::snapshot, "temperature", "N x F", kTemperature,
                "grain temperatures T = G_f.x + theta of each field (thermal only)"},
    SchemaEntry{P::snapshot, "k_direct", "3 x 3", kConductivity,
                "direct conductivity, total flux (thermal.measure_tensor)"},
    SchemaEntry{P::snapshot, "k_direct_cond", "3 x 3", kConductivity,
                "direct conductivity, conductive flux (thermal.measure_tensor)"},
    SchemaEntry{P::snapshot, "contact_segments", "2M x 3", kLength,
                "ends of each contact's line: x_i, then x_i + branch (for the XDMF file)"},
    SchemaEntry{P::snapshot, "contact_segment_nodes", "M x 2", "none (row index into contact_segments)",
                "line connectivity 2k, 2k + 1 of the contact segments (for the XDMF file)"},
    SchemaEntry{P::snapshot_contacts, "pairs", "M x 2", kIndex, "grain rows i < j of each contact, sorted"},
    SchemaEntry{P::snapshot_contacts, "branch", "M x 3", kLength,
                "r_c = x_j - x_i with j at its nearest Lees-Edwards image"},
    SchemaEntry{P::snapshot_contacts, "contact_radius", "M", kLength, "contact radius a"},
    SchemaEntry{P::snapshot_contacts, "normal_force", "M x 3", kForce, "normal force on j from i"},
    SchemaEntry{P::snapshot_contacts, "tangential_force", "M x 3", kForce, "tangential force on j from i"},
    SchemaEntry{P::snapshot_contacts, "conductance", "M", kConductance,
                "contact conductance H = 2 a ks (thermal only)"},
    SchemaEntry{P::snapshot_contacts, "heat_flow", "M x F", kPower,
                "heat flow from grain i to grain j, H (T_i - T_j) at j's nearest image, each field (thermal only)"},
};

constexpr std::string_view kUnitSystem =
    "the config's own units: lengths in the unit of grains.diameter, masses in the unit of the grain mass "
    "(material.density times a length^3), stresses in the unit of material.youngs_modulus, times in the unit "
    "these make (sqrt(mass / (length stress))), temperatures in the unit of the thermal.* temperatures, "
    "conductivities in the unit of material.conductivity; energy = force length, force = stress length^2; "
    "consistent units; see docs/model.md";

}  // namespace

std::span<const SchemaEntry> output_schema() { return kSchema; }

const SchemaEntry* find_schema_entry(SchemaPlace place, std::string_view name) {
  for (const SchemaEntry& e : kSchema)
    if (e.place == place && e.name == name) return &e;
  return nullptr;
}

std::string_view output_unit_system() { return kUnitSystem; }

void write_schema_header(Hdf5File& file) {
  file.set_attribute("/", "unit_system", std::string(kUnitSystem));
  file.set_attribute("/", "schema_version", kOutputSchemaVersion);
  for (const SchemaEntry& e : kSchema) {
    if (e.place != SchemaPlace::root_attribute) continue;
    std::string group = "/attribute_info/";
    group += e.name;
    file.create_group(group);
    file.set_attribute(group, "description", std::string(e.description));
    file.set_attribute(group, "units", std::string(e.units));
  }
}

void describe_dataset(Hdf5File& file, const std::string& path, SchemaPlace place) {
  const std::string name = path.substr(path.rfind('/') + 1);
  const SchemaEntry* e = find_schema_entry(place, name);
  if (e == nullptr) throw IoError("dataset '" + path + "' of '" + file.path() + "' is not in the output schema");
  file.set_attribute(path, "description", std::string(e->description));
  file.set_attribute(path, "units", std::string(e->units));
}

}  // namespace granheat::io
