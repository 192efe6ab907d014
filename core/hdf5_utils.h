// A small RAII layer over the HDF5 C API for the toolchain's .h5 files: handles that close
// themselves, deterministic writes (no timestamps) and checked reads whose errors name the file
// and the dataset.
//
// Include this only from .cc files: it pulls in <hdf5.h>, which gf_core keeps private.
#pragma once

#include "core/child_process.h"
#include "core/errors.h"
#include "core/file_utils.h"

#include <Eigen/Core>
#include <hdf5.h>

#include <cstdint>
#include <limits>
#include <mutex>
#include <string>
#include <type_traits>
#include <vector>

namespace gf {

// Owns one HDF5 identifier and releases it with the matching H5?close (H5Dclose, H5Sclose, …).
class H5Handle {
 public:
  using Closer = herr_t (*)(hid_t);
  H5Handle() = default;
  H5Handle(hid_t id, Closer closer) : id_(id), closer_(closer) {}
  H5Handle(H5Handle&& other) noexcept;
  H5Handle& operator=(H5Handle&& other) noexcept;
  H5Handle(const H5Handle&) = delete;
  H5Handle& operator=(const H5Handle&) = delete;
  ~H5Handle() { Close(); }

  hid_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }
  // Returns false if closing failed; that matters for a file, whose close flushes it.
  bool Close();

 private:
  hid_t id_ = H5I_INVALID_HID;
  Closer closer_ = nullptr;
};

// While alive, HDF5 stops printing its error stack to stderr (we throw instead). The setting is per
// thread in a thread-safe HDF5 build (Debian's is), so other threads keep theirs.
class H5QuietErrors {
 public:
  H5QuietErrors();
  ~H5QuietErrors();
  H5QuietErrors(const H5QuietErrors&) = delete;
  H5QuietErrors& operator=(const H5QuietErrors&) = delete;

 private:
  H5E_auto2_t function_ = nullptr;
  void* data_ = nullptr;
};

// " (most specific message on HDF5's error stack)", or "". Call right after the failing call.
std::string H5ErrorText();

template <typename T>
hid_t H5MemType() {
  if constexpr (std::is_same_v<T, double>) {
    return H5T_NATIVE_DOUBLE;
  } else if constexpr (std::is_same_v<T, float>) {
    return H5T_NATIVE_FLOAT;
  } else {
    static_assert(std::is_integral_v<T> && (sizeof(T) == 1 || sizeof(T) == 4 || sizeof(T) == 8));
    if constexpr (sizeof(T) == 1) return std::is_signed_v<T> ? H5T_NATIVE_INT8 : H5T_NATIVE_UINT8;
    if constexpr (sizeof(T) == 4) return std::is_signed_v<T> ? H5T_NATIVE_INT32 : H5T_NATIVE_UINT32;
    if constexpr (sizeof(T) == 8) return std::is_signed_v<T> ? H5T_NATIVE_INT64 : H5T_NATIVE_UINT64;
  }
}

// A transfer property list for one variable-length string. By default HDF5 converts vlen data
// through two zero-filled 1 MiB buffers, which cost ~5 ms per string; one string needs 16 bytes.
H5Handle H5SmallTransfer();

// "a scalar" or "2000x4x4".
std::string H5ShapeText(const std::vector<hsize_t>& shape);

// Chunking and compression of large arrays: chunks along the first dimension, shuffle + deflate.
struct H5Chunking {
  hsize_t rows = 65536;        // at most this many first-dimension entries per chunk (split evenly)
  unsigned deflate_level = 1;  // 0 = no compression
};

// Writes a new file. Every group and dataset is created without timestamps, so the same calls give
// the same bytes. Errors throw std::runtime_error naming `display_path` and the dataset.
class H5Writer {
 public:
  // Starts the file `path` (in memory until Close()); messages name `display_path` (an
  // AtomicFile's final path).
  H5Writer(const std::string& path, std::string display_path);

  void Group(const std::string& name);
  // Scalars and small arrays are stored compact (inside the object header).
  void Scalar(const std::string& name, double value);
  void Scalar(const std::string& name, int32_t value);
  void Scalar(const std::string& name, uint64_t value);
  // Variable-length UTF-8, as h5py stores a Python str.
  void String(const std::string& name, const std::string& value);
  // float64 of the given shape (row-major data; an empty shape is a scalar).
  void SmallDoubles(const std::string& name, const double* data, const std::vector<hsize_t>& shape);

  // A 1-D array stored as `file_type` (e.g. H5T_STD_I64LE), chunked as `chunking` says.
  template <typename T>
  void Array(const std::string& name,
             const std::vector<T>& values,
             hid_t file_type,
             const H5Chunking& chunking) {
    Array(name, values.data(), {values.size()}, file_type, chunking);
  }
  // An N-D array of the given shape (row-major data of shape's product entries), chunked along
  // the first dimension.
  template <typename T>
  void Array(const std::string& name,
             const T* data,
             const std::vector<hsize_t>& shape,
             hid_t file_type,
             const H5Chunking& chunking) {
    const H5Handle dataset = CreateChunked(name, file_type, shape, chunking);
    hsize_t count = 1;
    for (hsize_t extent : shape) count *= extent;
    if (count > 0) Write(dataset, name, H5MemType<T>(), data);
  }
  // N×4×4 float64, row-major as numpy has it; written one chunk at a time.
  void Matrices(const std::string& name,
                const std::vector<Eigen::Matrix4d>& matrices,
                const H5Chunking& chunking);

  // Writes the file to disk (it is built in memory until then); throws if that fails.
  void Close();

  [[noreturn]] void Fail(const std::string& name, const std::string& message) const;

 private:
  H5Handle Create(const std::string& name,
                  hid_t file_type,
                  const std::vector<hsize_t>& shape,
                  const H5Handle& dcpl);
  // Contiguous when empty (HDF5 cannot chunk an empty fixed-size dataset), else chunked.
  H5Handle CreateChunked(const std::string& name,
                         hid_t file_type,
                         std::vector<hsize_t> shape,
                         const H5Chunking& chunking);
  H5Handle CreateCompact(const std::string& name,
                         hid_t file_type,
                         const std::vector<hsize_t>& shape);
  void Write(const H5Handle& dataset,
             const std::string& name,
             hid_t mem_type,
             const void* data,
             hid_t dxpl = H5P_DEFAULT);

  std::string path_;       // named in messages
  std::string disk_path_;  // written by Close()
  H5Handle file_;
};

// An open dataset with its type and shape (H5Reader::Open).
struct H5Dataset {
  H5Handle id;
  H5Handle type;
  H5T_class_t type_class = H5T_NO_CLASS;
  std::vector<hsize_t> shape;  // empty for a scalar
  hsize_t count = 1;           // number of elements
};

// The most entries H5Reader reads from one dataset: 2^27, 1 GiB as float64 (8 million grasp poses).
inline constexpr hsize_t kH5MaxReadEntries = hsize_t{1} << 27;

// Reads an existing file. Errors throw InputError "<file>: dataset '<name>': <what was expected>".
class H5Reader {
 public:
  // Throws InputError if the file is missing, not HDF5 or unreadable.
  explicit H5Reader(std::string path);

  const std::string& path() const { return path_; }
  [[noreturn]] void Fail(const std::string& name, const std::string& message) const;

  // True when the object and every group on its path exist.
  bool Has(const std::string& name) const;
  // Fails "missing (required)" when absent.
  H5Dataset Open(const std::string& name) const;
  void Read(const H5Dataset& dataset,
            const std::string& name,
            hid_t mem_type,
            void* out,
            hid_t dxpl = H5P_DEFAULT) const;

  // Numbers of any integer or float type as double; every one must be finite.
  std::vector<double> Doubles(const std::string& name, std::vector<hsize_t>* shape) const;
  // A scalar, or an array of shape (1).
  double Scalar(const std::string& name) const;
  // Integers of any width; also h5py's bool (an enum over int8) and floats holding integers.
  std::vector<int64_t> Integers(const std::string& name, std::vector<hsize_t>* shape) const;
  // One string, fixed or variable length.
  std::string String(const std::string& name) const;
  // N×4×4 numbers as matrices (row-major in the file), each finite.
  std::vector<Eigen::Matrix4d> Matrices(const std::string& name) const;

  // A 1-D array of exactly `n` entries; `what` says what n counts (for the message).
  template <typename T>
  std::vector<T> Array(const std::string& name, size_t n, const std::string& what) const {
    std::vector<hsize_t> shape;
    std::vector<T> values;
    if constexpr (std::is_floating_point_v<T>) {
      values = Doubles(name, &shape);
    } else {
      const std::vector<int64_t> integers = Integers(name, &shape);
      values.reserve(integers.size());
      for (size_t i = 0; i < integers.size(); ++i) {
        if (!InRange<T>(integers[i])) Fail(name, "entry " + std::to_string(i) + " is out of range");
        values.push_back(static_cast<T>(integers[i]));
      }
    }
    if (shape.size() != 1 || shape[0] != n) {
      Fail(name,
           "expected " + std::to_string(n) + " entries (" + what + "), found shape " +
               H5ShapeText(shape));
    }
    return values;
  }

 private:
  template <typename T>
  static bool InRange(int64_t value) {
    if constexpr (std::is_unsigned_v<T>) {
      if (value < 0) return false;
    }
    if constexpr (sizeof(T) >= sizeof(int64_t)) {
      return true;
    } else {
      return value >= static_cast<int64_t>(std::numeric_limits<T>::min()) &&
             value <= static_cast<int64_t>(std::numeric_limits<T>::max());
    }
  }

  std::string path_;
  H5Handle file_;
};

// Every use of libhdf5 in the toolchain holds this lock (the two functions below). Its thread-safe
// build serialises calls anyway; the lock is for fork(): a child forked while another thread is
// inside libhdf5 would inherit its lock held and hang (ReadH5FileChecked forks).
std::mutex& H5ProcessLock();

// The longest a checked read may take in its child process (ReadH5FileChecked): damaged files can
// send libhdf5 into loops. A good file of make demo reads in under 1 ms (gf-bench-read), and one
// of the largest size a reader takes (kH5MaxReadEntries, 1 GiB) in seconds.
inline constexpr double kH5ReaderTimeoutSeconds = 60.0;

// Writes a set to `path` atomically: set.Check() first (std::invalid_argument), then
// write_all(set, writer) into a temporary in the same folder, renamed when the file is closed.
template <typename Set, typename WriteAll>
void WriteH5FileAtomically(const std::string& path, const Set& set, WriteAll&& write_all) {
  set.Check();
  const std::lock_guard<std::mutex> lock(H5ProcessLock());
  const H5QuietErrors quiet;
  AtomicFile atomic(path);
  {
    H5Writer writer(atomic.temp_path(), path);
    write_all(set, writer);
    writer.Close();
  }
  atomic.Commit();
}

// Reads a set with read_all(reader) and checks it; a failed Check() — a safety net, since the
// reader's own checks name the dataset — becomes an InputError naming the file.
//
// libhdf5 crashes (a segmentation fault in H5HG_read), overflows a buffer (H5VM_memcpyvv) and
// loops on some damaged files (the fuzzer and the sanitized mutation tests found them;
// docs/reliability.md). So
// the file is first read in a forked child process (core/child_process.h): a crash or a hang there
// becomes an InputError naming the file, and only a file the child read through is read here. The
// child may allocate at most kReaderMemoryHeadroomBytes (libhdf5 allocated 4 GB for a damaged
// ACRONYM-layout file the fuzzer made), so the parent never repeats such an allocation.
template <typename ReadAll>
auto ReadH5FileChecked(const std::string& path, ReadAll&& read_all) {
  const std::lock_guard<std::mutex> lock(H5ProcessLock());
  const auto read_and_check = [&] {
    const H5QuietErrors quiet;
    auto set = read_all(H5Reader(path));
    try {
      set.Check();
    } catch (const std::invalid_argument& e) {
      throw InputError(path + ": " + e.what());
    }
    return set;
  };
  RunInChildProcess(
      [&] {
        read_and_check();
        return std::string();
      },
      kH5ReaderTimeoutSeconds,
      path,
      kReaderMemoryHeadroomBytes);
  return read_and_check();
}

}  // namespace gf
