// Writes the small seed files of fuzz/corpus/hdf5/:
//   make_hdf5_seeds OUT_DIR
// Run by hand when the output layout changes; the outputs are committed (see
// fuzz/README.md). They are named *.hdf5, not *.h5, which .gitignore ignores. The first files are written by granheat's
// own writer, the others with the HDF5 C API directly, to cover what other writers (h5py, newer libhdf5 defaults) put
// in a file: the 1.10 "latest" format (superblock v3, dense link and attribute storage), other numeric types and byte
// orders, fixed-length strings, compact and compressed layouts, soft, dangling
// and external links, a link cycle, a user block.
#include <hdf5.h>

#include <cstdint>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

#include "granheat/io/hdf5_file.hpp"
#include "granheat/scenario/config.hpp"

namespace {

using granheat::io::Hdf5File;

// Aborts the generator on any HDF5 failure (it only ever writes valid files).
hid_t check(hid_t id, const char* what) {
  if (id < 0) throw std::runtime_error(std::string("HDF5 call failed: ") + what);
  return id;
}

void write_with_granheat(const std::string& dir) {
  {
    // Attributes of every kind on the root, a fixed dataset, an int dataset.
    Hdf5File f = Hdf5File::create(dir + "/attributes_datasets.hdf5");
    f.set_attribute("/", "granheat_version", "0.1.0");
    f.set_attribute("/", "config", granheat::config_to_toml(granheat::Config{}));
    f.set_attribute("/", "kappa", 1e-3);
    f.set_attribute("/", "count", std::int64_t{3});
    const std::vector<double> xyz{0.0, 0.5, 1.0, 1.5, 2.0, 2.5};
    const std::vector<std::int64_t> ids{0, 1};
    f.write_dataset("/snap/positions", xyz, {2, 3});
    f.write_dataset("/snap/ids", ids, {2});
    f.write_dataset("/scalar", std::vector<double>{42.0}, {});
    f.write_dataset("/empty_rows", std::vector<double>{}, {0, 3});
    f.set_attribute("/snap", "time", 0.25);
    f.set_attribute("/snap", "name", "first");
  }
  {
    // Chunked, extendable time series as the output writer makes them.
    Hdf5File f = Hdf5File::create(dir + "/timeseries.hdf5");
    for (int t = 0; t < 3; ++t) {
      const double v = 0.1 * t;
      f.append_row("/timeseries/strain", std::vector<double>{v}, {});
    }
    f.set_attribute("/", "normal_stress", 1e-3);
  }
  const Hdf5File empty = Hdf5File::create(dir + "/empty.hdf5");
}

void scalar_attribute(hid_t obj, const char* name, hid_t type, const void* value) {
  const hid_t space = check(H5Screate(H5S_SCALAR), "H5Screate");
  const hid_t attr = check(H5Acreate2(obj, name, type, space, H5P_DEFAULT, H5P_DEFAULT), name);
  check(H5Awrite(attr, type, value), name);
  H5Aclose(attr);
  H5Sclose(space);
}

void dataset(hid_t loc, const char* name, hid_t file_type, hid_t mem_type, const std::vector<hsize_t>& dims,
             const void* data, hid_t dcpl = H5P_DEFAULT) {
  const hid_t space = check(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), name);
  const hid_t dset = check(H5Dcreate2(loc, name, file_type, space, H5P_DEFAULT, dcpl, H5P_DEFAULT), name);
  if (data != nullptr) check(H5Dwrite(dset, mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), name);
  H5Dclose(dset);
  H5Sclose(space);
}

// The 1.10 "latest" format: superblock v3, v2 object headers, and (with the
// phase changes at 0) dense link and attribute storage in fractal heaps.
void write_latest_format(const std::string& dir) {
  const hid_t fapl = check(H5Pcreate(H5P_FILE_ACCESS), "fapl");
  check(H5Pset_libver_bounds(fapl, H5F_LIBVER_LATEST, H5F_LIBVER_LATEST), "libver");
  const hid_t file = check(H5Fcreate((dir + "/latest_format.hdf5").c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl), "file");
  const hid_t gcpl = check(H5Pcreate(H5P_GROUP_CREATE), "gcpl");
  check(H5Pset_link_phase_change(gcpl, 0, 0), "link phase change");
  check(H5Pset_attr_phase_change(gcpl, 0, 0), "attr phase change");
  const hid_t group = check(H5Gcreate2(file, "snap", H5P_DEFAULT, gcpl, H5P_DEFAULT), "group");
  const double time = 0.5;
  const std::int64_t count = 2;
  scalar_attribute(group, "time", H5T_NATIVE_DOUBLE, &time);
  scalar_attribute(group, "count", H5T_NATIVE_INT64, &count);
  const std::vector<double> xyz{0, 1, 2, 3, 4, 5};
  dataset(group, "positions", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {2, 3}, xyz.data());
  dataset(group, "Lx", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {1}, &time);
  H5Gclose(group);
  H5Pclose(gcpl);
  H5Fclose(file);
  H5Pclose(fapl);
}

// Types and layouts other writers use.
void write_types_layouts(const std::string& dir) {
  const hid_t file =
      check(H5Fcreate((dir + "/types_layouts.hdf5").c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), "file");
  const std::vector<float> f32{1.5F, -2.5F};
  const std::vector<std::int32_t> i32{7, -8, 9};
  const std::vector<double> f64{1.0, 2.0, 3.0, 4.0};
  dataset(file, "float32", H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, {2}, f32.data());
  dataset(file, "int32", H5T_STD_I32LE, H5T_NATIVE_INT32, {3}, i32.data());
  dataset(file, "big_endian", H5T_IEEE_F64BE, H5T_NATIVE_DOUBLE, {2, 2}, f64.data());
  dataset(file, "unwritten", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {4}, nullptr);  // reads the fill value
  {
    const hid_t dcpl = check(H5Pcreate(H5P_DATASET_CREATE), "dcpl");
    check(H5Pset_layout(dcpl, H5D_COMPACT), "compact");
    dataset(file, "compact", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {4}, f64.data(), dcpl);
    H5Pclose(dcpl);
  }
  {
    const hid_t dcpl = check(H5Pcreate(H5P_DATASET_CREATE), "dcpl");
    const hsize_t chunk[] = {2};
    check(H5Pset_chunk(dcpl, 1, chunk), "chunk");
    if (H5Zfilter_avail(H5Z_FILTER_DEFLATE) > 0) check(H5Pset_deflate(dcpl, 6), "deflate");
    check(H5Pset_shuffle(dcpl), "shuffle");
    check(H5Pset_fletcher32(dcpl), "fletcher32");
    dataset(file, "deflate", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {4}, f64.data(), dcpl);
    H5Pclose(dcpl);
  }
  {
    // Fixed-length ASCII string (numpy bytes_), an array attribute, a null
    // dataspace attribute (h5py Empty).
    const hid_t str = check(H5Tcopy(H5T_C_S1), "string type");
    check(H5Tset_size(str, 5), "string size");
    scalar_attribute(file, "name", str, "first");
    H5Tclose(str);
    const hsize_t two[] = {2};
    const hid_t space = check(H5Screate_simple(1, two, nullptr), "space");
    const hid_t attr = check(H5Acreate2(file, "kappa", H5T_IEEE_F64LE, space, H5P_DEFAULT, H5P_DEFAULT), "kappa");
    check(H5Awrite(attr, H5T_NATIVE_DOUBLE, f64.data()), "kappa");
    H5Aclose(attr);
    H5Sclose(space);
    const hid_t null_space = check(H5Screate(H5S_NULL), "null space");
    const hid_t null_attr =
        check(H5Acreate2(file, "strain", H5T_IEEE_F64LE, null_space, H5P_DEFAULT, H5P_DEFAULT), "null attribute");
    H5Aclose(null_attr);
    H5Sclose(null_space);
  }
  // Links: soft, dangling soft, a cycle back to the root, external.
  check(H5Lcreate_soft("/float32", file, "soft", H5P_DEFAULT, H5P_DEFAULT), "soft link");
  check(H5Lcreate_soft("/nowhere", file, "dangling", H5P_DEFAULT, H5P_DEFAULT), "dangling link");
  const hid_t group = check(H5Gcreate2(file, "loop", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), "group");
  check(H5Lcreate_hard(file, "/", group, "root", H5P_DEFAULT, H5P_DEFAULT), "hard link");
  H5Gclose(group);
  check(H5Lcreate_external("other.h5", "/x", file, "external", H5P_DEFAULT, H5P_DEFAULT), "external link");
  H5Fclose(file);
}

// A 512-byte user block before the superblock (the signature is at 512).
void write_user_block(const std::string& dir) {
  const hid_t fcpl = check(H5Pcreate(H5P_FILE_CREATE), "fcpl");
  check(H5Pset_userblock(fcpl, 512), "userblock");
  const hid_t file = check(H5Fcreate((dir + "/user_block.hdf5").c_str(), H5F_ACC_TRUNC, fcpl, H5P_DEFAULT), "file");
  const double kappa = 1e-3;
  scalar_attribute(file, "kappa", H5T_NATIVE_DOUBLE, &kappa);
  H5Fclose(file);
  H5Pclose(fcpl);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s OUT_DIR\n", argv[0]);
    return 1;
  }
  const std::string dir = argv[1];
  try {
    // Raw-API files first: granheat's wrapper unregisters the external link
    // class (process-wide) on its first create / open.
    write_types_layouts(dir);
    write_latest_format(dir);
    write_user_block(dir);
    write_with_granheat(dir);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "make_hdf5_seeds: %s\n", e.what());
    return 1;
  }
  return 0;
}
