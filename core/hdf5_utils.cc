#include "core/hdf5_utils.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <stdexcept>
#include <utility>

namespace gf {

H5Handle::H5Handle(H5Handle&& other) noexcept
    : id_(std::exchange(other.id_, H5I_INVALID_HID)), closer_(other.closer_) {}

H5Handle& H5Handle::operator=(H5Handle&& other) noexcept {
  std::swap(id_, other.id_);
  std::swap(closer_, other.closer_);
  return *this;
}

bool H5Handle::Close() {
  const hid_t id = std::exchange(id_, H5I_INVALID_HID);
  return id < 0 || closer_(id) >= 0;
}

H5QuietErrors::H5QuietErrors() {
  H5Eget_auto2(H5E_DEFAULT, &function_, &data_);
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
}

H5QuietErrors::~H5QuietErrors() { H5Eset_auto2(H5E_DEFAULT, function_, data_); }

std::string H5ErrorText() {
  std::string text;
  H5Ewalk2(
      H5E_DEFAULT,
      H5E_WALK_UPWARD,
      [](unsigned n, const H5E_error2_t* error, void* out) -> herr_t {
        if (n == 0 && error->desc != nullptr) *static_cast<std::string*>(out) = error->desc;
        return 0;
      },
      &text);
  return text.empty() ? "" : " (" + text + ")";
}

H5Handle H5SmallTransfer() {
  H5Handle dxpl(H5Pcreate(H5P_DATASET_XFER), H5Pclose);
  H5Pset_buffer(dxpl.get(), 4096, nullptr, nullptr);
  return dxpl;
}

std::string H5ShapeText(const std::vector<hsize_t>& shape) {
  if (shape.empty()) return "a scalar";
  std::string text;
  for (const hsize_t d : shape) text += (text.empty() ? "" : "x") + std::to_string(d);
  return text;
}

std::mutex& H5ProcessLock() {
  static std::mutex lock;
  return lock;
}

// ------------------------------------------------------------------------------------------------

H5Writer::H5Writer(const std::string& path, std::string display_path)
    : path_(std::move(display_path)), disk_path_(path) {
  H5Handle fcpl(H5Pcreate(H5P_FILE_CREATE), H5Pclose);
  H5Handle fapl(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
  // No timestamp in the root group's header either; STRONG close so that H5Fclose really closes
  // and flushes; objects in the 1.8 format so that older HDF5/h5py builds read the file.
  if (H5Pset_obj_track_times(fcpl.get(), false) < 0 ||
      H5Pset_fclose_degree(fapl.get(), H5F_CLOSE_STRONG) < 0 ||
      H5Pset_libver_bounds(fapl.get(), H5F_LIBVER_EARLIEST, H5F_LIBVER_V18) < 0) {
    Fail("", "cannot set up file properties");
  }
  // Built in memory (the core driver, nothing written to disk), then written in one piece by
  // Close(). libhdf5 keeps a file it could not flush open and crashes closing it at exit (seen on
  // a full disk: H5F__close_cb from H5_term_library); in memory, a full disk is our write's error.
  if (H5Pset_fapl_core(fapl.get(), 1 << 20, false) < 0) Fail("", "cannot set up file properties");
  file_ = H5Handle(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, fcpl.get(), fapl.get()), H5Fclose);
  if (!file_.valid()) Fail("", "cannot create the file");
}

void H5Writer::Fail(const std::string& name, const std::string& message) const {
  const std::string detail = H5ErrorText();
  throw std::runtime_error(path_ + ": " + (name.empty() ? "" : "'" + name + "': ") + message +
                           detail);
}

void H5Writer::Group(const std::string& name) {
  H5Handle gcpl(H5Pcreate(H5P_GROUP_CREATE), H5Pclose);
  if (H5Pset_obj_track_times(gcpl.get(), false) < 0) Fail(name, "cannot set up the group");
  H5Handle group(H5Gcreate2(file_.get(), name.c_str(), H5P_DEFAULT, gcpl.get(), H5P_DEFAULT),
                 H5Gclose);
  if (!group.valid()) Fail(name, "cannot create the group");
}

H5Handle H5Writer::Create(const std::string& name,
                          hid_t file_type,
                          const std::vector<hsize_t>& shape,
                          const H5Handle& dcpl) {
  H5Handle space(shape.empty()
                     ? H5Screate(H5S_SCALAR)
                     : H5Screate_simple(static_cast<int>(shape.size()), shape.data(), nullptr),
                 H5Sclose);
  if (!space.valid() || H5Pset_obj_track_times(dcpl.get(), false) < 0) {
    Fail(name, "cannot set up the dataset");
  }
  H5Handle dataset(
      H5Dcreate2(
          file_.get(), name.c_str(), file_type, space.get(), H5P_DEFAULT, dcpl.get(), H5P_DEFAULT),
      H5Dclose);
  if (!dataset.valid()) Fail(name, "cannot create the dataset");
  return dataset;
}

H5Handle H5Writer::CreateCompact(const std::string& name,
                                 hid_t file_type,
                                 const std::vector<hsize_t>& shape) {
  H5Handle dcpl(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
  if (H5Pset_layout(dcpl.get(), H5D_COMPACT) < 0) Fail(name, "cannot set up the dataset");
  return Create(name, file_type, shape, dcpl);
}

H5Handle H5Writer::CreateChunked(const std::string& name,
                                 hid_t file_type,
                                 std::vector<hsize_t> shape,
                                 const H5Chunking& chunking) {
  H5Handle dcpl(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
  if (!shape.empty() && shape[0] > 0) {
    // Equal chunks of at most chunking.rows: an uncompressed last chunk is stored whole, so
    // 100000 rows as 25 chunks of 4000 waste nothing where 4096-row chunks would waste 2400 rows.
    std::vector<hsize_t> chunk = shape;
    const hsize_t max_rows = std::max<hsize_t>(chunking.rows, 1);
    const hsize_t chunks = (shape[0] + max_rows - 1) / max_rows;
    chunk[0] = (shape[0] + chunks - 1) / chunks;
    bool ok = H5Pset_chunk(dcpl.get(), static_cast<int>(chunk.size()), chunk.data()) >= 0;
    if (ok && chunking.deflate_level > 0) {
      ok = H5Pset_shuffle(dcpl.get()) >= 0 &&
           H5Pset_deflate(dcpl.get(), chunking.deflate_level) >= 0;
    }
    if (!ok) Fail(name, "cannot set up chunking");
  }
  return Create(name, file_type, shape, dcpl);
}

void H5Writer::Write(const H5Handle& dataset,
                     const std::string& name,
                     hid_t mem_type,
                     const void* data,
                     hid_t dxpl) {
  if (H5Dwrite(dataset.get(), mem_type, H5S_ALL, H5S_ALL, dxpl, data) < 0) {
    Fail(name, "cannot write");
  }
}

void H5Writer::Scalar(const std::string& name, double value) {
  Write(CreateCompact(name, H5T_IEEE_F64LE, {}), name, H5T_NATIVE_DOUBLE, &value);
}

void H5Writer::Scalar(const std::string& name, int32_t value) {
  Write(CreateCompact(name, H5T_STD_I32LE, {}), name, H5T_NATIVE_INT32, &value);
}

void H5Writer::Scalar(const std::string& name, uint64_t value) {
  Write(CreateCompact(name, H5T_STD_U64LE, {}), name, H5T_NATIVE_UINT64, &value);
}

void H5Writer::String(const std::string& name, const std::string& value) {
  H5Handle type(H5Tcopy(H5T_C_S1), H5Tclose);
  if (H5Tset_size(type.get(), H5T_VARIABLE) < 0 || H5Tset_cset(type.get(), H5T_CSET_UTF8) < 0) {
    Fail(name, "cannot set up the string type");
  }
  const char* text = value.c_str();
  const H5Handle dxpl = H5SmallTransfer();
  Write(CreateCompact(name, type.get(), {}), name, type.get(), &text, dxpl.get());
}

void H5Writer::SmallDoubles(const std::string& name,
                            const double* data,
                            const std::vector<hsize_t>& shape) {
  const H5Handle dataset = CreateCompact(name, H5T_IEEE_F64LE, shape);
  if (std::find(shape.begin(), shape.end(), 0) == shape.end()) {
    Write(dataset, name, H5T_NATIVE_DOUBLE, data);
  }
}

void H5Writer::Matrices(const std::string& name,
                        const std::vector<Eigen::Matrix4d>& matrices,
                        const H5Chunking& chunking) {
  const hsize_t n = matrices.size();
  const H5Handle dataset = CreateChunked(name, H5T_IEEE_F64LE, {n, 4, 4}, chunking);
  if (n == 0) return;
  // Chunk-sized slabs: each chunk is compressed once and the row-major copy stays small.
  H5Handle dcpl(H5Dget_create_plist(dataset.get()), H5Pclose);
  hsize_t chunk[3] = {n, 4, 4};
  if (H5Pget_chunk(dcpl.get(), 3, chunk) < 0) Fail(name, "cannot read the chunk size");
  const hsize_t rows = chunk[0];
  H5Handle file_space(H5Dget_space(dataset.get()), H5Sclose);
  std::vector<double> buffer(rows * 16);
  for (hsize_t first = 0; first < n; first += rows) {
    const hsize_t count = std::min(rows, n - first);
    for (hsize_t i = 0; i < count; ++i) {
      Eigen::Map<Eigen::Matrix<double, 4, 4, Eigen::RowMajor>>(buffer.data() + 16 * i) =
          matrices[first + i];
    }
    const hsize_t start[3] = {first, 0, 0};
    const hsize_t slab[3] = {count, 4, 4};
    H5Handle mem_space(H5Screate_simple(3, slab, nullptr), H5Sclose);
    if (!file_space.valid() || !mem_space.valid() ||
        H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, start, nullptr, slab, nullptr) < 0 ||
        H5Dwrite(dataset.get(),
                 H5T_NATIVE_DOUBLE,
                 mem_space.get(),
                 file_space.get(),
                 H5P_DEFAULT,
                 buffer.data()) < 0) {
      Fail(name, "cannot write");
    }
  }
}

void H5Writer::Close() {
  if (H5Fflush(file_.get(), H5F_SCOPE_GLOBAL) < 0) Fail("", "cannot finish the file");
  const ssize_t size = H5Fget_file_image(file_.get(), nullptr, 0);
  if (size < 0) Fail("", "cannot finish the file");
  std::string image(static_cast<size_t>(size), '\0');
  if (H5Fget_file_image(file_.get(), image.data(), image.size()) != size) {
    Fail("", "cannot finish the file");
  }
  if (!file_.Close()) Fail("", "cannot finish the file");
  WriteWholeFile(disk_path_, image, path_);
}

// ------------------------------------------------------------------------------------------------

H5Reader::H5Reader(std::string path) : path_(std::move(path)) {
  std::error_code error;
  if (!std::filesystem::is_regular_file(path_, error)) {
    throw InputError(path_ + ": cannot open (no such file)");
  }
  if (H5Fis_hdf5(path_.c_str()) <= 0) throw InputError(path_ + ": not an HDF5 file");
  H5Handle fapl(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
#if H5_VERSION_GE(1, 10, 7)
  // Lock where the filesystem can, read anyway where it cannot (NFS, Lustre).
  H5Pset_file_locking(fapl.get(), true, true);
#endif
  file_ = H5Handle(H5Fopen(path_.c_str(), H5F_ACC_RDONLY, fapl.get()), H5Fclose);
  if (!file_.valid()) throw InputError(path_ + ": cannot open the HDF5 file" + H5ErrorText());
}

void H5Reader::Fail(const std::string& name, const std::string& message) const {
  throw InputError(path_ + ": dataset '" + name + "': " + message);
}

bool H5Reader::Has(const std::string& name) const {
  // H5Lexists fails rather than answering when a parent group is missing: walk the path.
  for (size_t end = name.find('/');; end = name.find('/', end + 1)) {
    if (H5Lexists(file_.get(), name.substr(0, end).c_str(), H5P_DEFAULT) <= 0) return false;
    if (end == std::string::npos) return true;
  }
}

H5Dataset H5Reader::Open(const std::string& name) const {
  if (!Has(name)) Fail(name, "missing (required)");
  H5Dataset d;
  d.id = H5Handle(H5Dopen2(file_.get(), name.c_str(), H5P_DEFAULT), H5Dclose);
  if (!d.id.valid()) Fail(name, "expected a dataset" + H5ErrorText());
  d.type = H5Handle(H5Dget_type(d.id.get()), H5Tclose);
  H5Handle space(H5Dget_space(d.id.get()), H5Sclose);
  const int rank = space.valid() ? H5Sget_simple_extent_ndims(space.get()) : -1;
  if (!d.type.valid() || rank < 0) Fail(name, "unreadable" + H5ErrorText());
  d.type_class = H5Tget_class(d.type.get());
  d.shape.resize(rank);
  H5Sget_simple_extent_dims(space.get(), d.shape.data(), nullptr);
  // A damaged or hostile header can declare any shape on a few bytes of disk (chunks never
  // written): refuse what could not be read into memory rather than try to allocate it.
  for (const hsize_t n : d.shape) {
    if (n != 0 && d.count > kH5MaxReadEntries / n) {
      Fail(name,
           "declares " + H5ShapeText(d.shape) + " entries, more than the " +
               std::to_string(kH5MaxReadEntries) + " (1 GiB as float64) a dataset may hold here");
    }
    d.count *= n;
  }
  return d;
}

void H5Reader::Read(
    const H5Dataset& d, const std::string& name, hid_t mem_type, void* out, hid_t dxpl) const {
  if (d.count > 0 && H5Dread(d.id.get(), mem_type, H5S_ALL, H5S_ALL, dxpl, out) < 0) {
    Fail(name, "cannot read" + H5ErrorText());
  }
}

std::vector<double> H5Reader::Doubles(const std::string& name, std::vector<hsize_t>* shape) const {
  const H5Dataset d = Open(name);
  if (d.type_class != H5T_FLOAT && d.type_class != H5T_INTEGER) Fail(name, "expected numbers");
  std::vector<double> values(d.count);
  Read(d, name, H5T_NATIVE_DOUBLE, values.data());
  for (size_t i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i])) Fail(name, "entry " + std::to_string(i) + " is not finite");
  }
  *shape = d.shape;
  return values;
}

double H5Reader::Scalar(const std::string& name) const {
  std::vector<hsize_t> shape;
  const std::vector<double> values = Doubles(name, &shape);
  if (values.size() != 1 || shape.size() > 1) {
    Fail(name, "expected a scalar, found shape " + H5ShapeText(shape));
  }
  return values[0];
}

std::vector<int64_t> H5Reader::Integers(const std::string& name,
                                        std::vector<hsize_t>* shape) const {
  const H5Dataset d = Open(name);
  std::vector<int64_t> values(d.count);
  if (d.type_class == H5T_INTEGER) {
    Read(d, name, H5T_NATIVE_INT64, values.data());
  } else if (d.type_class == H5T_ENUM) {
    // HDF5 converts enums only to enums: read the native enum and widen its base integers here.
    H5Handle base(H5Tget_super(d.type.get()), H5Tclose);
    const size_t size = base.valid() ? H5Tget_size(base.get()) : 0;
    if (size != 1 && size != 2 && size != 4 && size != 8) Fail(name, "unsupported enum type");
    const bool is_signed = H5Tget_sign(base.get()) == H5T_SGN_2;
    H5Handle native(H5Tget_native_type(d.type.get(), H5T_DIR_ASCEND), H5Tclose);
    std::vector<unsigned char> raw(d.count * size);
    Read(d, name, native.get(), raw.data());
    const uint64_t sign = uint64_t{1} << (8 * size - 1);
    for (size_t i = 0; i < values.size(); ++i) {
      uint64_t bits = 0;  // little-endian host (x86-64, aarch64)
      std::copy_n(raw.data() + i * size, size, reinterpret_cast<unsigned char*>(&bits));
      if (is_signed && size < 8 && (bits & sign) != 0) bits |= ~((sign << 1) - 1);
      values[i] = static_cast<int64_t>(bits);
    }
  } else if (d.type_class == H5T_FLOAT) {
    std::vector<double> doubles(d.count);
    Read(d, name, H5T_NATIVE_DOUBLE, doubles.data());
    for (size_t i = 0; i < doubles.size(); ++i) {
      if (!(std::abs(doubles[i]) < 9e15) || doubles[i] != std::round(doubles[i])) {
        Fail(name, "entry " + std::to_string(i) + " is not an integer");
      }
      values[i] = static_cast<int64_t>(doubles[i]);
    }
  } else {
    Fail(name, "expected integers");
  }
  *shape = d.shape;
  return values;
}

std::string H5Reader::String(const std::string& name) const {
  const H5Dataset d = Open(name);
  if (d.type_class != H5T_STRING) Fail(name, "expected a string");
  if (d.count != 1 || d.shape.size() > 1) {
    Fail(name, "expected one string, found shape " + H5ShapeText(d.shape));
  }
  // The file's character set: HDF5 does not convert between ASCII and UTF-8.
  H5Handle mem(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_cset(mem.get(), H5Tget_cset(d.type.get()));
  if (H5Tis_variable_str(d.type.get()) > 0) {
    H5Tset_size(mem.get(), H5T_VARIABLE);
    char* text = nullptr;
    const H5Handle dxpl = H5SmallTransfer();
    Read(d, name, mem.get(), &text, dxpl.get());
    std::string value = text != nullptr ? text : "";
    H5Handle space(H5Dget_space(d.id.get()), H5Sclose);
#if H5_VERSION_GE(1, 12, 0)
    H5Treclaim(mem.get(), space.get(), H5P_DEFAULT, &text);
#else
    H5Dvlen_reclaim(mem.get(), space.get(), H5P_DEFAULT, &text);
#endif
    return value;
  }
  const size_t size = H5Tget_size(d.type.get());
  std::vector<char> buffer(size + 1, '\0');
  H5Tset_size(mem.get(), size + 1);
  H5Tset_strpad(mem.get(), H5T_STR_NULLTERM);
  Read(d, name, mem.get(), buffer.data());
  std::string value(buffer.data());
  if (H5Tget_strpad(d.type.get()) == H5T_STR_SPACEPAD) value.erase(value.find_last_not_of(' ') + 1);
  return value;
}

std::vector<Eigen::Matrix4d> H5Reader::Matrices(const std::string& name) const {
  const H5Dataset d = Open(name);
  if (d.type_class != H5T_FLOAT) Fail(name, "expected floating-point numbers");
  if (d.shape.size() != 3 || d.shape[1] != 4 || d.shape[2] != 4) {
    Fail(name, "expected shape Nx4x4, found " + H5ShapeText(d.shape));
  }
  // Straight into the matrices (they have no padding), then row-major to Eigen's column-major in
  // place: no second copy of a few-million-entry array.
  static_assert(sizeof(Eigen::Matrix4d) == 16 * sizeof(double));
  std::vector<Eigen::Matrix4d> matrices(d.shape[0]);
  Read(d, name, H5T_NATIVE_DOUBLE, matrices.data());
  for (size_t i = 0; i < matrices.size(); ++i) {
    matrices[i].transposeInPlace();
    if (!matrices[i].allFinite()) Fail(name, "entry " + std::to_string(i) + " is not finite");
  }
  return matrices;
}

}  // namespace gf
