// libFuzzer target: arbitrary bytes as an HDF5 file, read through
// granheat::io::Hdf5File (open_read, then walk the groups and read every
// dataset and the attributes our writers use, like a checkpoint reader will).
//
// granheat::IoError (or any granheat::Error) is the expected outcome for a
// corrupt file; any other exception, a crash or a sanitizer report is a
// finding, and so is an HDF5 identifier left open after the file is closed
// (a handle our wrapper leaked). Crashes inside libhdf5 itself are upstream
// bugs: see fuzz/README.md for how they are triaged.
#include <hdf5.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "granheat/core/error.hpp"
#include "granheat/io/hdf5_file.hpp"
#include "granheat/scenario/config.hpp"

namespace {

using granheat::io::Hdf5File;

constexpr int kMaxDepth = 4;
constexpr int kMaxObjects = 64;

// Attribute names written by io/output_writer.cpp and app/run.cpp, plus the
// ones the seed generator uses.
const char* const kAttributes[] = {"granheat_version", "config", "kappa", "normal_stress", "time", "strain", "Lx",
                                   "shear_offset",     "count",  "name",  "description",   "units"};

std::string temp_path() {
  const char* dir = std::getenv("TMPDIR");
  return std::string(dir != nullptr && *dir != '\0' ? dir : "/tmp") + "/granheat_fuzz_" + std::to_string(::getpid()) +
         ".h5";
}

void read_attributes(const Hdf5File& f, const std::string& object) {
  try {
    (void)f.list_attributes(object);
  } catch (const granheat::Error&) {
  }
  for (const char* name : kAttributes) {
    try {
      (void)f.read_attribute_double(object, name);
    } catch (const granheat::Error&) {
    }
    try {
      (void)f.read_attribute_int(object, name);
    } catch (const granheat::Error&) {
    }
    try {
      const std::string text = f.read_attribute_string(object, name);
      if (std::string(name) == "config") {
        try {
          (void)granheat::parse_config(text, {}, "<hdf5 config attribute>");
        } catch (const granheat::Error&) {
        }
      }
    } catch (const granheat::Error&) {
    }
  }
}

void walk(const Hdf5File& f, const std::string& group, int depth, int& budget) {
  std::vector<std::string> children;
  try {
    children = f.list_children(group);
  } catch (const granheat::Error&) {
    return;
  }
  for (const std::string& name : children) {
    if (--budget < 0) return;
    const std::string path = (group == "/" ? "/" : group + "/") + name;
    if (!f.exists(path)) continue;
    read_attributes(f, path);
    std::vector<std::uint64_t> shape;
    try {
      (void)f.read_double(path, &shape);
    } catch (const granheat::Error&) {
    }
    try {
      (void)f.read_int(path, &shape);
    } catch (const granheat::Error&) {
    }
    try {
      (void)f.is_compressed(path);
    } catch (const granheat::Error&) {
    }
    if (depth < kMaxDepth) walk(f, path, depth + 1, budget);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::string path = temp_path();
  std::FILE* out = std::fopen(path.c_str(), "wb");
  if (out == nullptr) std::abort();
  if (size > 0 && std::fwrite(data, 1, size, out) != size) std::abort();
  std::fclose(out);

  try {
    const Hdf5File f = Hdf5File::open_read(path);
    read_attributes(f, "/");
    int budget = kMaxObjects;
    walk(f, "/", 0, budget);
  } catch (const granheat::Error&) {
    // not an HDF5 file, or one we reject: fine
  }
  std::remove(path.c_str());
  // Every identifier the wrapper opened must be closed again, whatever failed.
  const ssize_t open_ids = H5Fget_obj_count(H5F_OBJ_ALL, H5F_OBJ_ALL);
  if (open_ids != 0) {
    std::fprintf(stderr, "fuzz_hdf5_reader: %zd HDF5 identifiers still open after closing the file\n", open_ids);
    std::abort();
  }
  return 0;
}
