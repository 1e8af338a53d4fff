#include "granheat/io/hdf5_file.hpp"

#include <hdf5.h>

#include <algorithm>
#include <cstddef>
#include <type_traits>
#include <utility>

#include "granheat/core/error.hpp"

namespace granheat::io {
namespace {

// The header stores the file id as int64 so that it need not include hdf5.h.
static_assert(std::is_same_v<hid_t, std::int64_t>);

// Time-series chunks of ~16 KiB: big enough that per-chunk overhead is small,
// small enough that the read-modify-write of a partial chunk on every append
// (the dataset is reopened per call) stays cheap.
constexpr std::size_t kTargetChunkBytes = 16 * 1024;

// Owns one hid_t and closes it with the matching H5?close, so that nothing
// leaks when an exception unwinds through a half-finished operation.
class Handle {
 public:
  using Closer = herr_t (*)(hid_t);
  Handle(hid_t id, Closer close) : id_(id), close_(close) {}
  Handle(Handle&& other) noexcept
      : id_(std::exchange(other.id_, H5I_INVALID_HID)), close_(other.close_) {}
  Handle& operator=(Handle&&) = delete;  // not needed; keeps ownership simple
  ~Handle() {
    if (id_ >= 0) close_(id_);
  }
  hid_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }

 private:
  hid_t id_;
  Closer close_;
};

// HDF5's error-stack callback: keep the innermost (first detected) message,
// which is the specific one ("file signature not found", errno text, ...).
herr_t keep_innermost(unsigned n, const H5E_error2_t* err, void* out) {
  if (n != 0 || err->desc == nullptr) return 0;
  try {
    *static_cast<std::string*>(out) = err->desc;
  } catch (...) {
    return -1;  // never let an exception cross the C library
  }
  return 0;
}

// Throws IoError("<what>: <HDF5's reason>"). Must be called right after the
// failing H5* call, before anything else resets the error stack.
[[noreturn]] void fail(const std::string& what) {
  std::string reason;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, keep_innermost, &reason);
  H5Eclear2(H5E_DEFAULT);
  throw IoError(what + ": " + (reason.empty() ? "HDF5 error" : reason));
}

std::string in_file(const std::string& object, const std::string& file) {
  return "'" + object + "' in '" + file + "'";
}

// The error stack is per thread in thread-safe builds, so this is done on
// every open rather than once per process; it is idempotent and cheap.
void silence_hdf5() { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }

bool object_exists(hid_t file, const std::string& path) {
  if (path.empty()) return false;
  if (path == "/") return true;
  // H5Lexists requires every intermediate group to exist, so walk the path
  // one component at a time. A prefix that is a dataset makes H5Lexists fail
  // (negative), which also means "does not exist".
  for (std::size_t pos = path.find('/', 1); pos != std::string::npos;
       pos = path.find('/', pos + 1)) {
    if (H5Lexists(file, path.substr(0, pos).c_str(), H5P_DEFAULT) <= 0) return false;
  }
  // H5Oexists_by_name also rejects dangling soft links.
  return H5Lexists(file, path.c_str(), H5P_DEFAULT) > 0 &&
         H5Oexists_by_name(file, path.c_str(), H5P_DEFAULT) > 0;
}

// Link-creation properties that create missing intermediate groups.
Handle intermediate_groups_lcpl() {
  Handle lcpl(H5Pcreate(H5P_LINK_CREATE), H5Pclose);
  if (!lcpl.valid() || H5Pset_create_intermediate_group(lcpl.get(), 1) < 0)
    fail("cannot create HDF5 link properties");
  return lcpl;
}

// Opens the group or dataset at `path`; a clear "not found" error if absent.
Handle open_object(hid_t file, const std::string& file_path, const std::string& path) {
  if (!object_exists(file, path))
    throw IoError("object " + in_file(path, file_path) + " not found");
  Handle obj(H5Oopen(file, path.c_str(), H5P_DEFAULT), H5Oclose);
  if (!obj.valid()) fail("cannot open object " + in_file(path, file_path));
  return obj;
}

Handle open_dataset(hid_t file, const std::string& file_path, const std::string& path) {
  if (!object_exists(file, path))
    throw IoError("dataset " + in_file(path, file_path) + " not found");
  Handle obj = open_object(file, file_path, path);
  if (H5Iget_type(obj.get()) != H5I_DATASET)
    throw IoError("object " + in_file(path, file_path) + " is not a dataset");
  return obj;
}

// Rank 0 is a scalar dataspace; H5Screate_simple needs rank >= 1.
Handle make_space(const std::vector<hsize_t>& dims, const hsize_t* maxdims = nullptr) {
  Handle space(dims.empty() ? H5Screate(H5S_SCALAR)
                            : H5Screate_simple(static_cast<int>(dims.size()), dims.data(), maxdims),
               H5Sclose);
  if (!space.valid()) fail("cannot create HDF5 dataspace");
  return space;
}

std::vector<hsize_t> to_hsize(const std::vector<std::uint64_t>& shape) {
  return std::vector<hsize_t>(shape.begin(), shape.end());
}

std::uint64_t product(const std::vector<std::uint64_t>& shape) {
  std::uint64_t n = 1;
  for (std::uint64_t d : shape) n *= d;
  return n;
}

std::string shape_string(const std::vector<hsize_t>& dims) {
  std::string s = "(";
  for (std::size_t i = 0; i < dims.size(); ++i) s += (i ? ", " : "") + std::to_string(dims[i]);
  return s + ")";
}

// Extents of a dataset's or attribute's dataspace. A null dataspace (h5py's
// Empty) has no shape we could report, so it is rejected.
std::vector<hsize_t> extents(hid_t space, const std::string& what) {
  if (H5Sget_simple_extent_type(space) == H5S_NULL) throw IoError(what + " has a null dataspace");
  const int rank = H5Sget_simple_extent_ndims(space);
  if (rank < 0) fail("cannot read the shape of " + what);
  std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
  if (rank > 0 && H5Sget_simple_extent_dims(space, dims.data(), nullptr) < 0)
    fail("cannot read the shape of " + what);
  return dims;
}

void require_class(hid_t type, H5T_class_t expected, const std::string& what) {
  const H5T_class_t actual = H5Tget_class(type);
  if (actual != expected) {
    const char* name = expected == H5T_FLOAT     ? "floating-point"
                       : expected == H5T_INTEGER ? "integer"
                                                 : "string";
    throw IoError(what + " is not " + name);
  }
}

void write_fixed(hid_t file, const std::string& file_path, const std::string& path,
                 const void* data, std::size_t size, const std::vector<std::uint64_t>& shape,
                 hid_t file_type, hid_t mem_type) {
  const std::string where = "dataset " + in_file(path, file_path);
  if (product(shape) != size)
    throw IoError("cannot write " + where + ": shape " + shape_string(to_hsize(shape)) +
                  " does not hold " + std::to_string(size) + " values");
  if (object_exists(file, path)) {
    // Replace rather than fail, so re-writing a result is idempotent. (HDF5
    // does not reclaim the old storage; acceptable for small fixed datasets.)
    open_dataset(file, file_path, path);  // throws if it is a group
    if (H5Ldelete(file, path.c_str(), H5P_DEFAULT) < 0) fail("cannot replace " + where);
  }
  // Zero extents are fine for a contiguous dataset as long as no zero-size
  // write is issued; h5py then reads e.g. shape (0, 3).
  Handle space = make_space(to_hsize(shape));
  Handle lcpl = intermediate_groups_lcpl();
  Handle dset(H5Dcreate2(file, path.c_str(), file_type, space.get(), lcpl.get(), H5P_DEFAULT,
                         H5P_DEFAULT),
              H5Dclose);
  if (!dset.valid()) fail("cannot create " + where);
  if (size > 0 && H5Dwrite(dset.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0)
    fail("cannot write " + where);
}

template <class T>
std::vector<T> read_all(hid_t file, const std::string& file_path, const std::string& path,
                        H5T_class_t expected, hid_t mem_type, std::vector<std::uint64_t>* shape) {
  const std::string where = "dataset " + in_file(path, file_path);
  Handle dset = open_dataset(file, file_path, path);
  Handle type(H5Dget_type(dset.get()), H5Tclose);
  if (!type.valid()) fail("cannot read the type of " + where);
  require_class(type.get(), expected, where);
  Handle space(H5Dget_space(dset.get()), H5Sclose);
  if (!space.valid()) fail("cannot read the shape of " + where);
  const std::vector<hsize_t> dims = extents(space.get(), where);
  std::size_t n = 1;
  for (hsize_t d : dims) n *= static_cast<std::size_t>(d);
  std::vector<T> out(n);
  // HDF5 converts from the stored type (e.g. float32, int32) to T.
  if (n > 0 && H5Dread(dset.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()) < 0)
    fail("cannot read " + where);
  if (shape != nullptr) shape->assign(dims.begin(), dims.end());
  return out;
}

// Opens an attribute that must exist and hold exactly one value.
Handle open_attribute(hid_t file, const std::string& file_path, const std::string& object_path,
                      const std::string& name, const std::string& where) {
  Handle obj = open_object(file, file_path, object_path);
  const htri_t found = H5Aexists(obj.get(), name.c_str());
  if (found < 0) fail("cannot look up " + where);
  if (found == 0) throw IoError(where + " not found");
  Handle attr(H5Aopen(obj.get(), name.c_str(), H5P_DEFAULT), H5Aclose);
  if (!attr.valid()) fail("cannot open " + where);
  Handle space(H5Aget_space(attr.get()), H5Sclose);
  if (!space.valid() || H5Sget_simple_extent_npoints(space.get()) != 1)
    throw IoError(where + " is not a single value");
  return attr;
}

std::string attribute_where(const std::string& object_path, const std::string& name,
                            const std::string& file_path) {
  return "attribute '" + name + "' on " + in_file(object_path, file_path);
}

template <class T>
T read_scalar_attribute(hid_t file, const std::string& file_path, const std::string& object_path,
                        const std::string& name, H5T_class_t expected, hid_t mem_type) {
  const std::string where = attribute_where(object_path, name, file_path);
  Handle attr = open_attribute(file, file_path, object_path, name, where);
  Handle type(H5Aget_type(attr.get()), H5Tclose);
  if (!type.valid()) fail("cannot read the type of " + where);
  require_class(type.get(), expected, where);
  T value{};
  if (H5Aread(attr.get(), mem_type, &value) < 0) fail("cannot read " + where);
  return value;
}

// Creates (replacing any existing one) a scalar attribute and writes `value`.
void write_scalar_attribute(hid_t file, const std::string& file_path,
                            const std::string& object_path, const std::string& name,
                            hid_t file_type, hid_t mem_type, const void* value) {
  const std::string where = attribute_where(object_path, name, file_path);
  Handle obj = open_object(file, file_path, object_path);
  const htri_t found = H5Aexists(obj.get(), name.c_str());
  if (found < 0) fail("cannot look up " + where);
  if (found > 0 && H5Adelete(obj.get(), name.c_str()) < 0) fail("cannot replace " + where);
  Handle space = make_space({});
  Handle attr(H5Acreate2(obj.get(), name.c_str(), file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT),
              H5Aclose);
  if (!attr.valid()) fail("cannot create " + where);
  if (H5Awrite(attr.get(), mem_type, value) < 0) fail("cannot write " + where);
}

// A C string type of `size` bytes (or H5T_VARIABLE) in character set `cset`.
Handle string_type(std::size_t size, H5T_cset_t cset) {
  Handle type(H5Tcopy(H5T_C_S1), H5Tclose);
  if (!type.valid() || H5Tset_size(type.get(), size) < 0 || H5Tset_cset(type.get(), cset) < 0)
    fail("cannot create HDF5 string type");
  return type;
}

hid_t open_file(const std::string& path, unsigned flags, const char* mode) {
  silence_hdf5();
  const hid_t id = H5Fopen(path.c_str(), flags, H5P_DEFAULT);
  if (id < 0) fail("cannot open HDF5 file '" + path + "' " + mode);
  return id;
}

}  // namespace

Hdf5File Hdf5File::create(const std::string& path) {
  silence_hdf5();
  const hid_t id = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (id < 0) fail("cannot create HDF5 file '" + path + "'");
  return Hdf5File(path, id);
}

Hdf5File Hdf5File::open_read(const std::string& path) {
  return Hdf5File(path, open_file(path, H5F_ACC_RDONLY, "for reading"));
}

Hdf5File Hdf5File::open_readwrite(const std::string& path) {
  return Hdf5File(path, open_file(path, H5F_ACC_RDWR, "for writing"));
}

Hdf5File::Hdf5File(Hdf5File&& other) noexcept
    : path_(std::move(other.path_)), file_(std::exchange(other.file_, H5I_INVALID_HID)) {}

Hdf5File& Hdf5File::operator=(Hdf5File&& other) noexcept {
  if (this != &other) {
    if (file_ >= 0) H5Fclose(file_);
    path_ = std::move(other.path_);
    file_ = std::exchange(other.file_, H5I_INVALID_HID);
  }
  return *this;
}

// A close error cannot be reported from a destructor; callers that need to
// know that everything reached the disk call flush() first.
Hdf5File::~Hdf5File() {
  if (file_ >= 0) H5Fclose(file_);
}

bool Hdf5File::exists(const std::string& object_path) const {
  return object_exists(file_, object_path);
}

void Hdf5File::create_group(const std::string& group_path) {
  const std::string where = "group " + in_file(group_path, path_);
  if (object_exists(file_, group_path)) {
    Handle obj = open_object(file_, path_, group_path);
    if (H5Iget_type(obj.get()) != H5I_GROUP) throw IoError(where + " exists and is not a group");
    return;
  }
  Handle lcpl = intermediate_groups_lcpl();
  Handle group(H5Gcreate2(file_, group_path.c_str(), lcpl.get(), H5P_DEFAULT, H5P_DEFAULT),
               H5Gclose);
  if (!group.valid()) fail("cannot create " + where);
}

std::vector<std::string> Hdf5File::list_children(const std::string& group_path) const {
  const std::string where = "group " + in_file(group_path, path_);
  if (!object_exists(file_, group_path)) throw IoError(where + " not found");
  Handle group(H5Gopen2(file_, group_path.c_str(), H5P_DEFAULT), H5Gclose);
  if (!group.valid()) fail("cannot open " + where);
  H5G_info_t info;
  if (H5Gget_info(group.get(), &info) < 0) fail("cannot list " + where);
  // Index-based lookup instead of H5Literate: no C callback to guard.
  std::vector<std::string> names;
  names.reserve(info.nlinks);
  for (hsize_t i = 0; i < info.nlinks; ++i) {
    const ssize_t len = H5Lget_name_by_idx(group.get(), ".", H5_INDEX_NAME, H5_ITER_INC, i,
                                           nullptr, 0, H5P_DEFAULT);
    if (len < 0) fail("cannot list " + where);
    std::string name(static_cast<std::size_t>(len), '\0');
    if (H5Lget_name_by_idx(group.get(), ".", H5_INDEX_NAME, H5_ITER_INC, i, name.data(),
                           name.size() + 1, H5P_DEFAULT) < 0)
      fail("cannot list " + where);
    names.push_back(std::move(name));
  }
  std::sort(names.begin(), names.end());
  return names;
}

void Hdf5File::set_attribute(const std::string& object_path, const std::string& name,
                             double value) {
  write_scalar_attribute(file_, path_, object_path, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE,
                         &value);
}

void Hdf5File::set_attribute(const std::string& object_path, const std::string& name,
                             std::int64_t value) {
  write_scalar_attribute(file_, path_, object_path, name, H5T_STD_I64LE, H5T_NATIVE_INT64,
                         &value);
}

// Variable-length UTF-8: h5py returns str (fixed-length would come back as
// bytes). The value is a C string, so it ends at an embedded NUL.
void Hdf5File::set_attribute(const std::string& object_path, const std::string& name,
                             const std::string& value) {
  Handle type = string_type(H5T_VARIABLE, H5T_CSET_UTF8);
  const char* text = value.c_str();
  write_scalar_attribute(file_, path_, object_path, name, type.get(), type.get(), &text);
}

double Hdf5File::read_attribute_double(const std::string& object_path,
                                       const std::string& name) const {
  return read_scalar_attribute<double>(file_, path_, object_path, name, H5T_FLOAT,
                                       H5T_NATIVE_DOUBLE);
}

std::int64_t Hdf5File::read_attribute_int(const std::string& object_path,
                                          const std::string& name) const {
  return read_scalar_attribute<std::int64_t>(file_, path_, object_path, name, H5T_INTEGER,
                                             H5T_NATIVE_INT64);
}

// Accepts variable-length strings (ours, h5py's default) and fixed-length
// ones (numpy bytes_, Fortran/C writers).
std::string Hdf5File::read_attribute_string(const std::string& object_path,
                                            const std::string& name) const {
  const std::string where = attribute_where(object_path, name, path_);
  Handle attr = open_attribute(file_, path_, object_path, name, where);
  Handle stored(H5Aget_type(attr.get()), H5Tclose);
  if (!stored.valid()) fail("cannot read the type of " + where);
  require_class(stored.get(), H5T_STRING, where);
  // The memory type keeps the stored character set: HDF5 will not convert
  // between ASCII and UTF-8.
  const H5T_cset_t cset = H5Tget_cset(stored.get());
  const htri_t variable = H5Tis_variable_str(stored.get());
  if (variable < 0) fail("cannot read the type of " + where);
  if (variable > 0) {
    Handle mem = string_type(H5T_VARIABLE, cset);
    char* text = nullptr;
    if (H5Aread(attr.get(), mem.get(), &text) < 0) fail("cannot read " + where);
    std::string value = text != nullptr ? text : "";
    H5free_memory(text);  // allocated by the library during H5Aread
    return value;
  }
  const std::size_t size = H5Tget_size(stored.get());
  // NULLPAD of the full stored size: a NULLTERM type would drop the last
  // character of a string that fills the whole field.
  Handle mem = string_type(size, cset);
  if (H5Tset_strpad(mem.get(), H5T_STR_NULLPAD) < 0) fail("cannot create HDF5 string type");
  std::string value(size, '\0');
  if (H5Aread(attr.get(), mem.get(), value.data()) < 0) fail("cannot read " + where);
  value.resize(std::min(value.find('\0'), value.size()));
  return value;
}

void Hdf5File::write_dataset(const std::string& path, std::span<const double> data,
                             const std::vector<std::uint64_t>& shape) {
  write_fixed(file_, path_, path, data.data(), data.size(), shape, H5T_IEEE_F64LE,
              H5T_NATIVE_DOUBLE);
}

void Hdf5File::write_dataset(const std::string& path, std::span<const std::int64_t> data,
                             const std::vector<std::uint64_t>& shape) {
  write_fixed(file_, path_, path, data.data(), data.size(), shape, H5T_STD_I64LE,
              H5T_NATIVE_INT64);
}

void Hdf5File::append_row(const std::string& path, std::span<const double> row,
                          const std::vector<std::uint64_t>& row_shape) {
  const std::string where = "dataset " + in_file(path, path_);
  const std::vector<hsize_t> row_dims = to_hsize(row_shape);
  if (product(row_shape) != row.size())
    throw IoError("cannot append to " + where + ": row shape " + shape_string(row_dims) +
                  " does not hold " + std::to_string(row.size()) + " values");
  // Chunk extents must be positive, so a row with a zero extent cannot be stored.
  if (std::find(row_dims.begin(), row_dims.end(), hsize_t{0}) != row_dims.end())
    throw IoError("cannot append to " + where + ": row shape " + shape_string(row_dims) +
                  " has a zero extent");

  std::vector<hsize_t> dims{0};  // (T, row_shape...)
  dims.insert(dims.end(), row_dims.begin(), row_dims.end());
  const std::size_t rank = dims.size();

  if (!object_exists(file_, path)) {
    std::vector<hsize_t> maxdims = dims;
    maxdims[0] = H5S_UNLIMITED;
    std::vector<hsize_t> chunk = dims;
    chunk[0] = std::max<hsize_t>(1, kTargetChunkBytes / (sizeof(double) * row.size()));
    Handle space = make_space(dims, maxdims.data());
    Handle dcpl(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
    if (!dcpl.valid() || H5Pset_chunk(dcpl.get(), static_cast<int>(rank), chunk.data()) < 0)
      fail("cannot set up chunking for " + where);
    Handle lcpl = intermediate_groups_lcpl();
    Handle created(H5Dcreate2(file_, path.c_str(), H5T_IEEE_F64LE, space.get(), lcpl.get(),
                              dcpl.get(), H5P_DEFAULT),
                   H5Dclose);
    if (!created.valid()) fail("cannot create " + where);
  }

  Handle dset = open_dataset(file_, path_, path);
  Handle type(H5Dget_type(dset.get()), H5Tclose);
  if (!type.valid()) fail("cannot read the type of " + where);
  require_class(type.get(), H5T_FLOAT, where);
  {
    Handle space(H5Dget_space(dset.get()), H5Sclose);
    if (!space.valid()) fail("cannot read the shape of " + where);
    const std::vector<hsize_t> stored = extents(space.get(), where);
    if (stored.size() != rank || !std::equal(row_dims.begin(), row_dims.end(), stored.begin() + 1))
      throw IoError("cannot append to " + where + ": row shape " + shape_string(row_dims) +
                    " does not match the dataset shape " + shape_string(stored));
    std::vector<hsize_t> maxdims(rank);
    if (H5Sget_simple_extent_dims(space.get(), nullptr, maxdims.data()) < 0)
      fail("cannot read the shape of " + where);
    if (maxdims[0] != H5S_UNLIMITED)
      throw IoError("cannot append to " + where + ": it is not extendable");
    dims[0] = stored[0];
  }

  // Grow by one row, then write the new last row as a hyperslab.
  std::vector<hsize_t> start(rank, 0);
  start[0] = dims[0];
  ++dims[0];
  if (H5Dset_extent(dset.get(), dims.data()) < 0) fail("cannot extend " + where);
  Handle file_space(H5Dget_space(dset.get()), H5Sclose);
  std::vector<hsize_t> count = dims;
  count[0] = 1;
  if (!file_space.valid() || H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, start.data(),
                                                 nullptr, count.data(), nullptr) < 0)
    fail("cannot select the new row of " + where);
  Handle mem_space = make_space({static_cast<hsize_t>(row.size())});
  if (H5Dwrite(dset.get(), H5T_NATIVE_DOUBLE, mem_space.get(), file_space.get(), H5P_DEFAULT,
               row.data()) < 0)
    fail("cannot append to " + where);
}

std::vector<double> Hdf5File::read_double(const std::string& path,
                                          std::vector<std::uint64_t>* shape) const {
  return read_all<double>(file_, path_, path, H5T_FLOAT, H5T_NATIVE_DOUBLE, shape);
}

std::vector<std::int64_t> Hdf5File::read_int(const std::string& path,
                                             std::vector<std::uint64_t>* shape) const {
  return read_all<std::int64_t>(file_, path_, path, H5T_INTEGER, H5T_NATIVE_INT64, shape);
}

// Restart support: rows written after a checkpoint are dropped by shrinking
// the time series back to the checkpoint's row count.
void Hdf5File::truncate_rows(const std::string& path, std::uint64_t rows) {
  const std::string where = "dataset " + in_file(path, path_);
  Handle dset = open_dataset(file_, path_, path);
  std::vector<hsize_t> dims;
  {
    Handle space(H5Dget_space(dset.get()), H5Sclose);
    if (!space.valid()) fail("cannot read the shape of " + where);
    dims = extents(space.get(), where);
  }
  if (dims.empty()) throw IoError("cannot truncate scalar " + where);
  if (dims[0] < rows)
    throw IoError("cannot truncate " + where + " to " + std::to_string(rows) + " rows: it has only " +
                  std::to_string(dims[0]));
  dims[0] = rows;
  if (H5Dset_extent(dset.get(), dims.data()) < 0) fail("cannot truncate " + where);
}

void Hdf5File::remove(const std::string& object_path) {
  if (!object_exists(file_, object_path)) return;
  if (H5Ldelete(file_, object_path.c_str(), H5P_DEFAULT) < 0)
    fail("cannot remove " + in_file(object_path, path_));
}

void Hdf5File::flush() {
  if (H5Fflush(file_, H5F_SCOPE_GLOBAL) < 0) fail("cannot flush HDF5 file '" + path_ + "'");
}

}  // namespace granheat::io
