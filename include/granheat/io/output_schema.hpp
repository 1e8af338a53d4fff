#pragma once
// The output's schema as one table: every root attribute and dataset an
// output can hold, with its shape, its units (in the config's own unit
// system, docs/model.md "Units") and a short description. The writer stores
// the description and units beside each object, so the file describes
// itself; docs/output.md lists the same names (a test checks it).
//
//   dataset D            attributes D.description, D.units
//   root attribute A     the group /attribute_info/A (root attributes cannot
//                        carry attributes) with attributes description, units
//   root                 unit_system (a sentence) and schema_version
//
// schema_version is raised when a name changes meaning, shape or units or
// is removed; adding a name keeps it (readers ignore what they do not know).
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

#include "granheat/io/hdf5_file.hpp"

namespace granheat::io {

inline constexpr std::int64_t kOutputSchemaVersion = 1;

// Where a name lives.
enum class SchemaPlace {
  root_attribute,     // attribute of "/"
  timeseries,         // /timeseries/NAME
  snapshot,           // /snapshots/NNNNNN/NAME
  snapshot_contacts,  // /snapshots/NNNNNN/contacts/NAME
  snapshot_attribute  // attribute of /snapshots/NNNNNN (documented, not described in the file)
};

struct SchemaEntry {
  SchemaPlace place;
  std::string_view name;
  std::string_view shape;  // e.g. "T x 3 x 3"; "" for a scalar attribute
  std::string_view units;
  std::string_view description;
};

std::span<const SchemaEntry> output_schema();
// The entry of `name` at `place`, or nullptr.
const SchemaEntry* find_schema_entry(SchemaPlace place, std::string_view name);
// The root attribute unit_system: what the units of the table mean.
std::string_view output_unit_system();

// Writes unit_system, schema_version and /attribute_info for every root
// attribute of the table (those an output may carry).
void write_schema_header(Hdf5File& file);
// Sets description and units on the dataset at `path` (its last component
// is its name at `place`); IoError if the table does not know it.
void describe_dataset(Hdf5File& file, const std::string& path, SchemaPlace place);

}  // namespace granheat::io
