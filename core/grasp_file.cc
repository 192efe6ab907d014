#include "core/grasp_file.h"

#include "core/file_utils.h"
#include "core/json_utils.h"

#include <hdf5.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <stdexcept>
#include <type_traits>
#include <utility>

namespace gf {
namespace {

// Dataset paths. ACRONYM's first, then ours (grasps/graspflow/ per grasp, graspflow/ per file).
constexpr const char* kTransforms = "grasps/transforms";
constexpr const char* kFlex = "grasps/qualities/flex/";
constexpr const char* kLabel = "grasps/qualities/flex/object_in_gripper";
constexpr const char* kOurGrasps = "grasps/graspflow/";
constexpr const char* kOurFile = "graspflow/";
constexpr int32_t kFormatVersion = 1;

// Chunks of ~512 KiB uncompressed: large enough that a 100k-grasp file is a few dozen chunks, small
// enough that reading a slice stays cheap. Shuffle + deflate 1 costs little time and saves about a
// third on transforms (their bottom rows and sign/exponent bytes compress well).
constexpr hsize_t kTransformChunkRows = 4096;
constexpr hsize_t kArrayChunkLength = 65536;
constexpr unsigned kDeflateLevel = 1;

// Owns one HDF5 identifier and releases it with the matching H5?close.
class Handle {
 public:
  using Closer = herr_t (*)(hid_t);
  Handle() = default;
  Handle(hid_t id, Closer closer) : id_(id), closer_(closer) {}
  Handle(Handle&& other) noexcept
      : id_(std::exchange(other.id_, H5I_INVALID_HID)), closer_(other.closer_) {}
  Handle& operator=(Handle&& other) noexcept {
    std::swap(id_, other.id_);
    std::swap(closer_, other.closer_);
    return *this;
  }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  ~Handle() { Close(); }

  hid_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }
  // Closing a file flushes it, so its result matters; elsewhere it is ignored.
  bool Close() {
    const hid_t id = std::exchange(id_, H5I_INVALID_HID);
    return id < 0 || closer_(id) >= 0;
  }

 private:
  hid_t id_ = H5I_INVALID_HID;
  Closer closer_ = nullptr;
};

// HDF5 prints its error stack to stderr by default; we report errors as exceptions instead. The
// setting is per thread (the library is built thread-safe), so other threads are not affected.
class QuietHdf5Errors {
 public:
  QuietHdf5Errors() {
    H5Eget_auto2(H5E_DEFAULT, &function_, &data_);
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  }
  ~QuietHdf5Errors() { H5Eset_auto2(H5E_DEFAULT, function_, data_); }
  QuietHdf5Errors(const QuietHdf5Errors&) = delete;
  QuietHdf5Errors& operator=(const QuietHdf5Errors&) = delete;

 private:
  H5E_auto2_t function_ = nullptr;
  void* data_ = nullptr;
};

// The most specific message on the current error stack; call before any other HDF5 call.
std::string Hdf5ErrorText() {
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

template <typename T>
hid_t MemType() {
  if constexpr (std::is_same_v<T, double>) {
    return H5T_NATIVE_DOUBLE;
  } else {
    static_assert(std::is_integral_v<T> && (sizeof(T) == 1 || sizeof(T) == 4 || sizeof(T) == 8));
    if constexpr (sizeof(T) == 1) return std::is_signed_v<T> ? H5T_NATIVE_INT8 : H5T_NATIVE_UINT8;
    if constexpr (sizeof(T) == 4) return std::is_signed_v<T> ? H5T_NATIVE_INT32 : H5T_NATIVE_UINT32;
    if constexpr (sizeof(T) == 8) return std::is_signed_v<T> ? H5T_NATIVE_INT64 : H5T_NATIVE_UINT64;
  }
}

bool HasUnitBottomRow(const Eigen::Matrix4d& T) {
  return (T.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() <= 1e-6;
}

std::string ShapeText(const std::vector<hsize_t>& shape) {
  if (shape.empty()) return "a scalar";
  std::string text;
  for (const hsize_t d : shape) text += (text.empty() ? "" : "x") + std::to_string(d);
  return text;
}

// The first field in which two object infos differ, or nullptr.
const char* FirstDifference(const GraspObjectInfo& a, const GraspObjectInfo& b) {
  if (a.file != b.file) return "object.file";
  if (a.scale != b.scale) return "object.scale";
  if (a.density != b.density) return "object.density";
  if (a.mass != b.mass) return "object.mass";
  if (a.friction != b.friction) return "object.friction";
  if (a.inertia != b.inertia) return "object.inertia";
  if (a.com != b.com) return "object.com";
  if (a.volume != b.volume) return "object.volume";
  return nullptr;
}

// ------------------------------------------------------------------------------------------------
// Writing

enum class Layout { kCompact, kContiguous, kChunked };

class Writer {
 public:
  // Creates `temp_path`; messages name `final_path`, the file the caller asked for.
  Writer(const std::string& temp_path, std::string final_path) : path_(std::move(final_path)) {
    Handle fcpl(H5Pcreate(H5P_FILE_CREATE), H5Pclose);
    Handle fapl(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
    // No timestamps (the root group's header too) so the same set gives the same bytes; STRONG
    // close so H5Fclose really closes and flushes; v1.8 objects so old h5py/HDF5 builds read us.
    if (H5Pset_obj_track_times(fcpl.get(), false) < 0 ||
        H5Pset_fclose_degree(fapl.get(), H5F_CLOSE_STRONG) < 0 ||
        H5Pset_libver_bounds(fapl.get(), H5F_LIBVER_EARLIEST, H5F_LIBVER_V18) < 0) {
      Fail("", "cannot set up file properties");
    }
    file_ = Handle(H5Fcreate(temp_path.c_str(), H5F_ACC_TRUNC, fcpl.get(), fapl.get()), H5Fclose);
    if (!file_.valid()) Fail("", "cannot create the file");
  }

  [[noreturn]] void Fail(const std::string& name, const std::string& message) const {
    const std::string detail = Hdf5ErrorText();
    throw std::runtime_error(path_ + ": " + (name.empty() ? "" : "dataset '" + name + "': ") +
                             message + detail);
  }

  void Group(const std::string& name) {
    Handle gcpl(H5Pcreate(H5P_GROUP_CREATE), H5Pclose);
    if (H5Pset_obj_track_times(gcpl.get(), false) < 0) Fail(name, "cannot set up the group");
    Handle group(H5Gcreate2(file_.get(), name.c_str(), H5P_DEFAULT, gcpl.get(), H5P_DEFAULT),
                 H5Gclose);
    if (!group.valid()) Fail(name, "cannot create the group");
  }

  // `shape` empty: a scalar. `chunk` is used only with Layout::kChunked.
  Handle Create(const std::string& name,
                hid_t file_type,
                const std::vector<hsize_t>& shape,
                Layout layout,
                const std::vector<hsize_t>& chunk = {}) {
    Handle space(shape.empty()
                     ? H5Screate(H5S_SCALAR)
                     : H5Screate_simple(static_cast<int>(shape.size()), shape.data(), nullptr),
                 H5Sclose);
    Handle dcpl(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
    bool ok = space.valid() && dcpl.valid() && H5Pset_obj_track_times(dcpl.get(), false) >= 0;
    if (ok && layout == Layout::kCompact) ok = H5Pset_layout(dcpl.get(), H5D_COMPACT) >= 0;
    if (ok && layout == Layout::kChunked) {
      ok = H5Pset_chunk(dcpl.get(), static_cast<int>(chunk.size()), chunk.data()) >= 0 &&
           H5Pset_shuffle(dcpl.get()) >= 0 && H5Pset_deflate(dcpl.get(), kDeflateLevel) >= 0;
    }
    if (!ok) Fail(name, "cannot set up the dataset");
    Handle dataset(H5Dcreate2(file_.get(),
                              name.c_str(),
                              file_type,
                              space.get(),
                              H5P_DEFAULT,
                              dcpl.get(),
                              H5P_DEFAULT),
                   H5Dclose);
    if (!dataset.valid()) Fail(name, "cannot create the dataset");
    return dataset;
  }

  template <typename T>
  void Write(const Handle& dataset, const std::string& name, hid_t mem_type, const T* data) {
    if (H5Dwrite(dataset.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0) {
      Fail(name, "cannot write");
    }
  }

  void Scalar(const std::string& name, double value) {
    Write(Create(name, H5T_IEEE_F64LE, {}, Layout::kCompact), name, H5T_NATIVE_DOUBLE, &value);
  }

  void Scalar(const std::string& name, hid_t file_type, hid_t mem_type, const void* value) {
    Write(Create(name, file_type, {}, Layout::kCompact), name, mem_type, value);
  }

  // Variable-length UTF-8, as h5py stores a Python str (ACRONYM's object/file, gripper/type).
  void String(const std::string& name, const std::string& value) {
    Handle type(H5Tcopy(H5T_C_S1), H5Tclose);
    if (H5Tset_size(type.get(), H5T_VARIABLE) < 0 || H5Tset_cset(type.get(), H5T_CSET_UTF8) < 0) {
      Fail(name, "cannot set up the string type");
    }
    const char* text = value.c_str();
    Write(Create(name, type.get(), {}, Layout::kCompact), name, type.get(), &text);
  }

  void SmallDoubles(const std::string& name, const double* data, std::vector<hsize_t> shape) {
    const Handle dataset = Create(name, H5T_IEEE_F64LE, shape, Layout::kCompact);
    if (std::find(shape.begin(), shape.end(), 0) == shape.end()) {
      Write(dataset, name, H5T_NATIVE_DOUBLE, data);
    }
  }

  // A per-grasp 1-D array, converted to `file_type` on write.
  template <typename T>
  void PerGrasp(const std::string& name, const std::vector<T>& values, hid_t file_type) {
    const hsize_t n = values.size();
    const Handle dataset = Create(name,
                                  file_type,
                                  {n},
                                  n == 0 ? Layout::kContiguous : Layout::kChunked,
                                  {std::min(n, kArrayChunkLength)});
    if (n > 0) Write(dataset, name, MemType<T>(), values.data());
  }

  // N×4×4 row-major, written one chunk at a time so the row-major copy stays small.
  void Transforms(const std::vector<Eigen::Matrix4d>& transforms) {
    const hsize_t n = transforms.size();
    const hsize_t rows = std::min(n, kTransformChunkRows);
    const Handle dataset = Create(kTransforms,
                                  H5T_IEEE_F64LE,
                                  {n, 4, 4},
                                  n == 0 ? Layout::kContiguous : Layout::kChunked,
                                  {rows, 4, 4});
    if (n == 0) return;
    Handle file_space(H5Dget_space(dataset.get()), H5Sclose);
    std::vector<double> buffer(rows * 16);
    for (hsize_t first = 0; first < n; first += rows) {
      const hsize_t count = std::min(rows, n - first);
      for (hsize_t i = 0; i < count; ++i) {
        Eigen::Map<Eigen::Matrix<double, 4, 4, Eigen::RowMajor>>(buffer.data() + 16 * i) =
            transforms[first + i];
      }
      const hsize_t start[3] = {first, 0, 0};
      const hsize_t slab[3] = {count, 4, 4};
      Handle mem_space(H5Screate_simple(3, slab, nullptr), H5Sclose);
      if (!file_space.valid() || !mem_space.valid() ||
          H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, start, nullptr, slab, nullptr) <
              0 ||
          H5Dwrite(dataset.get(),
                   H5T_NATIVE_DOUBLE,
                   mem_space.get(),
                   file_space.get(),
                   H5P_DEFAULT,
                   buffer.data()) < 0) {
        Fail(kTransforms, "cannot write");
      }
    }
  }

  void Close() {
    if (!file_.Close()) Fail("", "cannot finish the file");
  }

 private:
  std::string path_;
  Handle file_;
};

void WriteAll(Writer& w, const GraspSet& set) {
  w.Group("object");
  w.String("object/file", set.object.file);
  w.Scalar("object/scale", set.object.scale);
  w.Scalar("object/density", set.object.density);
  w.Scalar("object/mass", set.object.mass);
  w.Scalar("object/friction", set.object.friction);
  const Eigen::Matrix<double, 3, 3, Eigen::RowMajor> inertia = set.object.inertia;
  w.SmallDoubles("object/inertia", inertia.data(), {3, 3});
  w.SmallDoubles("object/com", set.object.com.data(), {3});
  w.Scalar("object/volume", set.object.volume);

  w.Group("gripper");
  w.String("gripper/type", set.gripper_type);
  // ACRONYM stores one value as a scalar; keep that shape so their readers see what they expect.
  const std::vector<double>& config = set.gripper_configuration;
  w.SmallDoubles("gripper/configuration",
                 config.data(),
                 config.size() == 1 ? std::vector<hsize_t>{} : std::vector<hsize_t>{config.size()});

  w.Group("grasps");
  w.Transforms(set.T_obj_grasp);
  w.Group("grasps/qualities");
  w.Group("grasps/qualities/flex");
  w.PerGrasp(kLabel, set.object_in_gripper, H5T_STD_I64LE);
  const std::pair<const char*, const std::vector<double>*> motions[] = {
      {"object_motion_during_closing_linear", &set.closing_linear},
      {"object_motion_during_closing_angular", &set.closing_angular},
      {"object_motion_during_shaking_linear", &set.shaking_linear},
      {"object_motion_during_shaking_angular", &set.shaking_angular}};
  for (const auto& [name, values] : motions) {
    if (!values->empty()) w.PerGrasp(std::string(kFlex) + name, *values, H5T_IEEE_F64LE);
  }

  w.Group("grasps/graspflow");
  const std::string g = kOurGrasps;
  if (!set.reason.empty()) w.PerGrasp(g + "reason", set.reason, H5T_STD_U8LE);
  if (!set.source.empty()) w.PerGrasp(g + "source", set.source, H5T_STD_U8LE);
  if (!set.final_width.empty()) w.PerGrasp(g + "final_width", set.final_width, H5T_IEEE_F64LE);
  if (!set.contact_count.empty()) {
    w.PerGrasp(g + "contact_count", set.contact_count, H5T_STD_I32LE);
  }
  if (!set.candidate_index.empty()) {
    w.PerGrasp(g + "candidate_index", set.candidate_index, H5T_STD_I64LE);
  }

  w.Group("graspflow");
  const std::string f = kOurFile;
  w.Scalar(f + "format_version", H5T_STD_I32LE, H5T_NATIVE_INT32, &kFormatVersion);
  w.String(f + "producer", set.producer);
  w.Scalar(f + "seed", H5T_STD_U64LE, H5T_NATIVE_UINT64, &set.seed);
  w.String(f + "options_json", set.options_json);
}

// ------------------------------------------------------------------------------------------------
// Reading

struct Dataset {
  Handle id;
  Handle type;
  H5T_class_t type_class = H5T_NO_CLASS;
  std::vector<hsize_t> shape;
  hsize_t count = 1;  // number of elements
};

class Reader {
 public:
  explicit Reader(std::string path) : path_(std::move(path)) {
    std::error_code error;
    if (!std::filesystem::is_regular_file(path_, error)) {
      throw InputError(path_ + ": cannot open grasp file (no such file)");
    }
    if (H5Fis_hdf5(path_.c_str()) <= 0) throw InputError(path_ + ": not an HDF5 file");
    file_ = Handle(H5Fopen(path_.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
    if (!file_.valid()) {
      throw InputError(path_ + ": cannot open the HDF5 file" + Hdf5ErrorText());
    }
  }

  [[noreturn]] void Fail(const std::string& name, const std::string& message) const {
    throw InputError(path_ + ": dataset '" + name + "': " + message);
  }

  // True when every component of the path exists (H5Lexists needs its parents to exist).
  bool Has(const std::string& name) const {
    for (size_t end = name.find('/');; end = name.find('/', end + 1)) {
      const std::string prefix = name.substr(0, end);
      if (H5Lexists(file_.get(), prefix.c_str(), H5P_DEFAULT) <= 0) return false;
      if (end == std::string::npos) return true;
    }
  }

  Dataset Open(const std::string& name) const {
    if (!Has(name)) Fail(name, "missing (required)");
    Dataset d;
    d.id = Handle(H5Dopen2(file_.get(), name.c_str(), H5P_DEFAULT), H5Dclose);
    if (!d.id.valid()) Fail(name, "expected a dataset" + Hdf5ErrorText());
    d.type = Handle(H5Dget_type(d.id.get()), H5Tclose);
    Handle space(H5Dget_space(d.id.get()), H5Sclose);
    const int rank = space.valid() ? H5Sget_simple_extent_ndims(space.get()) : -1;
    if (!d.type.valid() || rank < 0) Fail(name, "unreadable" + Hdf5ErrorText());
    d.type_class = H5Tget_class(d.type.get());
    d.shape.resize(rank);
    H5Sget_simple_extent_dims(space.get(), d.shape.data(), nullptr);
    for (const hsize_t n : d.shape) d.count *= n;
    return d;
  }

  void Read(const Dataset& d, const std::string& name, hid_t mem_type, void* out) const {
    if (d.count > 0 && H5Dread(d.id.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, out) < 0) {
      Fail(name, "cannot read" + Hdf5ErrorText());
    }
  }

  // Numbers of any integer or float type, converted to double; all must be finite.
  std::vector<double> Doubles(const std::string& name, std::vector<hsize_t>* shape) const {
    const Dataset d = Open(name);
    if (d.type_class != H5T_FLOAT && d.type_class != H5T_INTEGER) Fail(name, "expected numbers");
    std::vector<double> values(d.count);
    Read(d, name, H5T_NATIVE_DOUBLE, values.data());
    for (size_t i = 0; i < values.size(); ++i) {
      if (!std::isfinite(values[i])) Fail(name, "entry " + std::to_string(i) + " is not finite");
    }
    *shape = d.shape;
    return values;
  }

  double Scalar(const std::string& name) const {
    std::vector<hsize_t> shape;
    const std::vector<double> values = Doubles(name, &shape);
    if (values.size() != 1 || shape.size() > 1) {
      Fail(name, "expected a scalar, found shape " + ShapeText(shape));
    }
    return values[0];
  }

  // Integers of any width; also h5py's bool (an enum over int8) and integral floats.
  std::vector<int64_t> Integers(const std::string& name, std::vector<hsize_t>* shape) const {
    const Dataset d = Open(name);
    std::vector<int64_t> values(d.count);
    if (d.type_class == H5T_INTEGER) {
      Read(d, name, H5T_NATIVE_INT64, values.data());
    } else if (d.type_class == H5T_ENUM) {
      // HDF5 does not convert enums to integers: read the raw base integers ourselves.
      Handle base(H5Tget_super(d.type.get()), H5Tclose);
      const size_t size = base.valid() ? H5Tget_size(base.get()) : 0;
      if (size != 1 && size != 2 && size != 4 && size != 8) Fail(name, "unsupported enum type");
      const bool is_signed = H5Tget_sign(base.get()) == H5T_SGN_2;
      Handle native(H5Tget_native_type(d.type.get(), H5T_DIR_ASCEND), H5Tclose);
      std::vector<unsigned char> raw(d.count * size);
      Read(d, name, native.get(), raw.data());
      for (size_t i = 0; i < values.size(); ++i) {
        uint64_t bits = 0;
        std::copy_n(raw.data() + i * size, size, reinterpret_cast<unsigned char*>(&bits));
        const uint64_t sign = uint64_t{1} << (8 * size - 1);
        if (is_signed && size < 8 && (bits & sign)) bits |= ~((sign << 1) - 1);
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

  std::string String(const std::string& name) const {
    const Dataset d = Open(name);
    if (d.type_class != H5T_STRING) Fail(name, "expected a string");
    if (d.count != 1 || d.shape.size() > 1) {
      Fail(name, "expected one string, found shape " + ShapeText(d.shape));
    }
    // Memory type with the file's character set: HDF5 does not convert between ASCII and UTF-8.
    Handle mem(H5Tcopy(H5T_C_S1), H5Tclose);
    H5Tset_cset(mem.get(), H5Tget_cset(d.type.get()));
    if (H5Tis_variable_str(d.type.get()) > 0) {
      H5Tset_size(mem.get(), H5T_VARIABLE);
      char* text = nullptr;
      Read(d, name, mem.get(), &text);
      std::string value = text != nullptr ? text : "";
      Handle space(H5Dget_space(d.id.get()), H5Sclose);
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
    if (H5Tget_strpad(d.type.get()) == H5T_STR_SPACEPAD) {
      value.erase(value.find_last_not_of(' ') + 1);
    }
    return value;
  }

  // A per-grasp 1-D array of n entries.
  template <typename T>
  std::vector<T> PerGrasp(const std::string& name, size_t n) const {
    std::vector<hsize_t> shape;
    std::vector<T> values;
    if constexpr (std::is_floating_point_v<T>) {
      values = Doubles(name, &shape);
    } else {
      const std::vector<int64_t> integers = Integers(name, &shape);
      values.reserve(integers.size());
      for (size_t i = 0; i < integers.size(); ++i) {
        if (integers[i] < std::numeric_limits<T>::min() ||
            integers[i] > std::numeric_limits<T>::max()) {
          Fail(name, "entry " + std::to_string(i) + " is out of range");
        }
        values.push_back(static_cast<T>(integers[i]));
      }
    }
    if (shape.size() != 1 || shape[0] != n) {
      Fail(name,
           "expected " + std::to_string(n) + " entries (one per grasp in " + kTransforms +
               "), found shape " + ShapeText(shape));
    }
    return values;
  }

  std::vector<Eigen::Matrix4d> Transforms() const {
    const Dataset d = Open(kTransforms);
    if (d.type_class != H5T_FLOAT) Fail(kTransforms, "expected floating-point numbers");
    if (d.shape.size() != 3 || d.shape[1] != 4 || d.shape[2] != 4) {
      Fail(kTransforms, "expected shape Nx4x4, found " + ShapeText(d.shape));
    }
    // Read straight into the matrices (no padding between them), then turn row-major into Eigen's
    // column-major in place: no second copy of a few-million-grasp array.
    static_assert(sizeof(Eigen::Matrix4d) == 16 * sizeof(double));
    std::vector<Eigen::Matrix4d> transforms(d.shape[0]);
    Read(d, kTransforms, H5T_NATIVE_DOUBLE, transforms.data());
    for (size_t i = 0; i < transforms.size(); ++i) {
      transforms[i].transposeInPlace();
      if (!transforms[i].allFinite()) {
        Fail(kTransforms, "grasp " + std::to_string(i) + " is not finite");
      }
      if (!HasUnitBottomRow(transforms[i])) {
        Fail(kTransforms, "grasp " + std::to_string(i) + ": bottom row is not (0, 0, 0, 1)");
      }
    }
    return transforms;
  }

 private:
  std::string path_;
  Handle file_;
};

GraspSet ReadAll(const Reader& r) {
  GraspSet set;
  set.object.file = r.String("object/file");
  set.object.scale = r.Scalar("object/scale");
  if (!(set.object.scale > 0)) r.Fail("object/scale", "expected a positive number");
  set.object.density = r.Scalar("object/density");
  set.object.mass = r.Scalar("object/mass");
  set.object.friction = r.Scalar("object/friction");
  set.object.volume = r.Scalar("object/volume");
  std::vector<hsize_t> shape;
  const std::vector<double> inertia = r.Doubles("object/inertia", &shape);
  if (shape != std::vector<hsize_t>{3, 3}) {
    r.Fail("object/inertia", "expected shape 3x3, found " + ShapeText(shape));
  }
  set.object.inertia =
      Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(inertia.data());
  const std::vector<double> com = r.Doubles("object/com", &shape);
  if (shape != std::vector<hsize_t>{3}) {
    r.Fail("object/com", "expected shape 3, found " + ShapeText(shape));
  }
  set.object.com = Eigen::Vector3d(com[0], com[1], com[2]);

  set.gripper_type = r.String("gripper/type");
  set.gripper_configuration = r.Doubles("gripper/configuration", &shape);
  if (shape.size() > 1) {
    r.Fail("gripper/configuration", "expected a scalar or a 1-D array, found " + ShapeText(shape));
  }

  set.T_obj_grasp = r.Transforms();
  const size_t n = set.size();
  set.object_in_gripper = r.PerGrasp<int>(kLabel, n);
  for (size_t i = 0; i < n; ++i) {
    if (set.object_in_gripper[i] != 0 && set.object_in_gripper[i] != 1) {
      r.Fail(kLabel, "entry " + std::to_string(i) + " is not 0 or 1");
    }
  }
  const std::string flex = kFlex;
  const auto motion = [&](const char* name, std::vector<double>* out) {
    if (r.Has(flex + name)) *out = r.PerGrasp<double>(flex + name, n);
  };
  motion("object_motion_during_closing_linear", &set.closing_linear);
  motion("object_motion_during_closing_angular", &set.closing_angular);
  motion("object_motion_during_shaking_linear", &set.shaking_linear);
  motion("object_motion_during_shaking_angular", &set.shaking_angular);

  const std::string g = kOurGrasps;
  const auto enums = [&](const char* name, int count, std::vector<uint8_t>* out) {
    if (!r.Has(g + name)) return;
    *out = r.PerGrasp<uint8_t>(g + name, n);
    for (size_t i = 0; i < n; ++i) {
      if ((*out)[i] >= count) {
        r.Fail(g + name,
               "entry " + std::to_string(i) + " is " + std::to_string((*out)[i]) +
                   ", expected 0.." + std::to_string(count - 1));
      }
    }
  };
  enums("reason", kNumGraspReasons, &set.reason);
  enums("source", kNumGraspSources, &set.source);
  if (r.Has(g + "final_width")) set.final_width = r.PerGrasp<double>(g + "final_width", n);
  if (r.Has(g + "contact_count")) {
    set.contact_count = r.PerGrasp<int32_t>(g + "contact_count", n);
  }
  if (r.Has(g + "candidate_index")) {
    set.candidate_index = r.PerGrasp<int64_t>(g + "candidate_index", n);
  }

  if (r.Has("graspflow")) {
    const std::string f = kOurFile;
    const std::vector<int64_t> version = r.Integers(f + "format_version", &shape);
    if (version.size() != 1 || version[0] != kFormatVersion) {
      r.Fail(f + "format_version", "expected " + std::to_string(kFormatVersion));
    }
    set.producer = r.String(f + "producer");
    set.options_json = r.String(f + "options_json");
    const Dataset seed = r.Open(f + "seed");
    if (seed.type_class != H5T_INTEGER || seed.count != 1 || seed.shape.size() > 0) {
      r.Fail(f + "seed", "expected an integer scalar");
    }
    r.Read(seed, f + "seed", H5T_NATIVE_UINT64, &set.seed);
  }
  return set;
}

}  // namespace

// ------------------------------------------------------------------------------------------------

const char* ToString(GraspReason reason) {
  switch (reason) {
    case GraspReason::kHeld:
      return "held";
    case GraspReason::kCollision:
      return "collision";
    case GraspReason::kEmpty:
      return "empty";
    case GraspReason::kLostWhileClosing:
      return "lost_closing";
    case GraspReason::kLostWhileShaking:
      return "lost_shaking";
    case GraspReason::kNotSimulated:
      return "not_simulated";
  }
  return "unknown";
}

const char* ToString(GraspSource source) {
  switch (source) {
    case GraspSource::kAntipodal:
      return "antipodal";
    case GraspSource::kRandom:
      return "random";
    case GraspSource::kFarNegative:
      return "far_negative";
    case GraspSource::kPerturbed:
      return "perturbed";
    case GraspSource::kImported:
      return "imported";
  }
  return "unknown";
}

bool GraspObjectInfo::operator==(const GraspObjectInfo& other) const {
  return FirstDifference(*this, other) == nullptr;
}

void GraspSet::Check() const {
  const size_t n = size();
  const auto fail = [](const std::string& field, const std::string& message) {
    throw std::invalid_argument("GraspSet field '" + field + "': " + message);
  };
  const auto check_size = [&](const char* field, size_t count, bool optional) {
    if (count != n && !(optional && count == 0)) {
      fail(field,
           "has " + std::to_string(count) + " entries, expected " + (optional ? "0 or " : "") +
               std::to_string(n) + " (one per grasp)");
    }
  };
  const auto check_finite = [&](const char* field, const std::vector<double>& values) {
    for (size_t i = 0; i < values.size(); ++i) {
      if (!std::isfinite(values[i])) fail(field, "entry " + std::to_string(i) + " is not finite");
    }
  };
  const auto check_text = [&](const char* field, const std::string& text) {
    if (text.find('\0') != std::string::npos) fail(field, "contains a NUL byte");
  };

  check_text("object.file", object.file);
  check_text("gripper_type", gripper_type);
  check_text("options_json", options_json);
  check_text("producer", producer);
  if (!std::isfinite(object.scale) || !(object.scale > 0)) fail("object.scale", "expected > 0");
  const std::pair<const char*, double> scalars[] = {{"object.density", object.density},
                                                    {"object.mass", object.mass},
                                                    {"object.friction", object.friction},
                                                    {"object.volume", object.volume}};
  for (const auto& [field, value] : scalars) {
    if (!std::isfinite(value)) fail(field, "not finite");
  }
  if (!object.inertia.allFinite()) fail("object.inertia", "not finite");
  if (!object.com.allFinite()) fail("object.com", "not finite");
  check_finite("gripper_configuration", gripper_configuration);

  for (size_t i = 0; i < n; ++i) {
    if (!T_obj_grasp[i].allFinite() || !HasUnitBottomRow(T_obj_grasp[i])) {
      fail("T_obj_grasp",
           "entry " + std::to_string(i) + " is not finite or its bottom row is not (0, 0, 0, 1)");
    }
  }
  check_size("object_in_gripper", object_in_gripper.size(), false);
  for (size_t i = 0; i < n; ++i) {
    if (object_in_gripper[i] != 0 && object_in_gripper[i] != 1) {
      fail("object_in_gripper", "entry " + std::to_string(i) + " is not 0 or 1");
    }
  }
  const std::pair<const char*, const std::vector<double>*> doubles[] = {
      {"closing_linear", &closing_linear},
      {"closing_angular", &closing_angular},
      {"shaking_linear", &shaking_linear},
      {"shaking_angular", &shaking_angular},
      {"final_width", &final_width}};
  for (const auto& [field, values] : doubles) {
    check_size(field, values->size(), true);
    check_finite(field, *values);
  }
  check_size("reason", reason.size(), true);
  check_size("source", source.size(), true);
  check_size("contact_count", contact_count.size(), true);
  check_size("candidate_index", candidate_index.size(), true);
  for (size_t i = 0; i < reason.size(); ++i) {
    if (reason[i] >= kNumGraspReasons) fail("reason", "entry " + std::to_string(i) + " unknown");
  }
  for (size_t i = 0; i < source.size(); ++i) {
    if (source[i] >= kNumGraspSources) fail("source", "entry " + std::to_string(i) + " unknown");
  }
}

void GraspSet::Append(const GraspSet& other) {
  Check();
  other.Check();
  if (other.empty()) return;
  if (empty()) {
    *this = other;
    return;
  }
  const auto fail = [](const std::string& field, const std::string& message) {
    throw std::invalid_argument("GraspSet::Append: field '" + field + "' " + message);
  };
  if (const char* field = FirstDifference(object, other.object)) fail(field, "differs");
  if (gripper_type != other.gripper_type) fail("gripper_type", "differs");
  if (gripper_configuration != other.gripper_configuration) {
    fail("gripper_configuration", "differs");
  }

  // All checks and reservations first, so that a throw leaves *this as it was.
  const auto each = [&](auto&& action) {
    action("T_obj_grasp", T_obj_grasp, other.T_obj_grasp);
    action("object_in_gripper", object_in_gripper, other.object_in_gripper);
    action("closing_linear", closing_linear, other.closing_linear);
    action("closing_angular", closing_angular, other.closing_angular);
    action("shaking_linear", shaking_linear, other.shaking_linear);
    action("shaking_angular", shaking_angular, other.shaking_angular);
    action("reason", reason, other.reason);
    action("source", source, other.source);
    action("final_width", final_width, other.final_width);
    action("contact_count", contact_count, other.contact_count);
    action("candidate_index", candidate_index, other.candidate_index);
  };
  each([&](const char* field, auto& mine, const auto& theirs) {
    if (mine.empty() != theirs.empty()) {
      fail(field,
           mine.empty() ? "is recorded only in the appended set"
                        : "is not recorded in the appended set");
    }
  });
  each([](const char*, auto& mine, const auto& theirs) {
    mine.reserve(mine.size() + theirs.size());
  });
  each([](const char*, auto& mine, const auto& theirs) {
    mine.insert(mine.end(), theirs.begin(), theirs.end());
  });
}

void WriteGraspFile(const std::string& path, const GraspSet& set) {
  set.Check();
  const QuietHdf5Errors quiet;
  AtomicFile atomic(path);
  {
    Writer writer(atomic.temp_path(), path);
    WriteAll(writer, set);
    writer.Close();
  }
  atomic.Commit();
}

GraspSet ReadGraspFile(const std::string& path) {
  const QuietHdf5Errors quiet;
  const Reader reader(path);
  GraspSet set = ReadAll(reader);
  try {
    set.Check();  // a safety net: the reader's own checks name the dataset
  } catch (const std::invalid_argument& e) {
    throw InputError(path + ": " + e.what());
  }
  return set;
}

}  // namespace gf
