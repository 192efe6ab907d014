// The hull cache of convex_decomposition.h: DecompositionKey, SaveHulls, LoadHulls,
// DecomposeConvexCached.
#include "core/file_utils.h"
#include "core/json_utils.h"
#include "datagen/convex_decomposition.h"

#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <stdexcept>

namespace gf {
namespace {

constexpr char kMagic[8] = {'G', 'F', 'H', 'U', 'L', 'L', 'S', '\0'};
constexpr uint32_t kFormatVersion = 1;
// Bumped whenever the decomposition's output changes, so DecompositionKey marks old caches stale.
constexpr uint64_t kAlgorithmVersion = 3;
// Far above anything the decomposition produces; a count beyond it means a corrupt file.
constexpr uint32_t kMaxHulls = 1 << 16;
constexpr uint32_t kMaxPointsPerHull = 1 << 16;

struct Fnv64 {
  uint64_t hash = 1469598103934665603ull;
  void Bytes(const void* data, size_t size) {
    const auto* bytes = static_cast<const unsigned char*>(data);
    for (size_t i = 0; i < size; ++i) {
      hash ^= bytes[i];
      hash *= 1099511628211ull;
    }
  }
  void U64(uint64_t v) {
    unsigned char b[8];
    for (int i = 0; i < 8; ++i) b[i] = static_cast<unsigned char>(v >> (8 * i));
    Bytes(b, 8);
  }
  void Double(double v) {
    uint64_t bits;
    std::memcpy(&bits, &v, sizeof bits);
    U64(bits);
  }
};

// Little-endian serialisation, independent of the host's byte order.
void PutU32(std::string* out, uint32_t v) {
  for (int i = 0; i < 4; ++i) out->push_back(static_cast<char>((v >> (8 * i)) & 0xff));
}
void PutU64(std::string* out, uint64_t v) {
  for (int i = 0; i < 8; ++i) out->push_back(static_cast<char>((v >> (8 * i)) & 0xff));
}

class Reader {
 public:
  Reader(const std::string& data, const std::string& path) : data_(data), path_(path) {}
  uint64_t U(int bytes) {
    if (pos_ + bytes > data_.size()) Fail("truncated");
    uint64_t v = 0;
    for (int i = 0; i < bytes; ++i) {
      v |= static_cast<uint64_t>(static_cast<unsigned char>(data_[pos_ + i])) << (8 * i);
    }
    pos_ += bytes;
    return v;
  }
  double Double() {
    const uint64_t bits = U(8);
    double v;
    std::memcpy(&v, &bits, sizeof v);
    if (!std::isfinite(v)) Fail("non-finite coordinate");
    return v;
  }
  size_t pos() const { return pos_; }
  [[noreturn]] void Fail(const std::string& what) const {
    throw InputError(path_ + ": hull cache: " + what + " (at byte " + std::to_string(pos_) +
                     "); delete the file to recompute it");
  }

 private:
  const std::string& data_;
  const std::string& path_;
  size_t pos_ = 0;
};

}  // namespace

uint64_t DecompositionKey(const TriangleMesh& mesh, const ConvexDecompositionOptions& options) {
  Fnv64 h;
  h.U64(kFormatVersion);
  h.U64(kAlgorithmVersion);
  h.U64(mesh.vertices.size());
  for (const Eigen::Vector3d& v : mesh.vertices) {
    for (int i = 0; i < 3; ++i) h.Double(v[i]);
  }
  h.U64(mesh.faces.size());
  for (const Eigen::Vector3i& f : mesh.faces) {
    for (int i = 0; i < 3; ++i) h.U64(static_cast<uint64_t>(static_cast<int64_t>(f[i])));
  }
  h.U64(static_cast<uint64_t>(options.max_hulls));
  h.Double(options.concavity);
  h.U64(static_cast<uint64_t>(options.max_vertices_per_hull));
  h.U64(static_cast<uint64_t>(options.hacd_max_faces));
  h.U64(static_cast<uint64_t>(options.hacd_clusters));
  h.Double(options.compacity_weight);
  h.Double(options.volume_weight);
  h.Double(options.min_hull_volume_fraction);
  return h.hash;
}

void SaveHulls(const std::string& path, const std::vector<HullPoints>& hulls, uint64_t key) {
  if (hulls.size() > kMaxHulls) throw std::invalid_argument("SaveHulls: too many hulls");
  std::string data(kMagic, sizeof kMagic);
  PutU32(&data, kFormatVersion);
  PutU64(&data, key);
  PutU32(&data, static_cast<uint32_t>(hulls.size()));
  for (const HullPoints& hull : hulls) {
    if (hull.size() > kMaxPointsPerHull) throw std::invalid_argument("SaveHulls: hull too large");
    PutU32(&data, static_cast<uint32_t>(hull.size()));
    for (const Eigen::Vector3d& p : hull) {
      for (int i = 0; i < 3; ++i) {
        uint64_t bits;
        std::memcpy(&bits, &p[i], sizeof bits);
        PutU64(&data, bits);
      }
    }
  }
  Fnv64 checksum;
  checksum.Bytes(data.data(), data.size());
  PutU64(&data, checksum.hash);
  WriteFileAtomically(path, data);
}

std::vector<HullPoints> LoadHulls(const std::string& path, uint64_t* key) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": hull cache: cannot open the file");
  const std::string data((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  Reader reader(data, path);
  if (data.size() < sizeof kMagic || std::memcmp(data.data(), kMagic, sizeof kMagic) != 0) {
    reader.Fail("not a GFHULLS file (bad magic)");
  }
  if (data.size() < sizeof kMagic + 8) reader.Fail("truncated");
  Fnv64 checksum;
  checksum.Bytes(data.data(), data.size() - 8);
  uint64_t stored = 0;
  for (int i = 0; i < 8; ++i) {
    stored |= static_cast<uint64_t>(static_cast<unsigned char>(data[data.size() - 8 + i]))
              << (8 * i);
  }
  if (stored != checksum.hash) reader.Fail("checksum mismatch (corrupted or truncated)");

  reader.U(8);  // the magic, checked above
  const uint32_t version = static_cast<uint32_t>(reader.U(4));
  if (version != kFormatVersion) reader.Fail("unsupported version " + std::to_string(version));
  const uint64_t file_key = reader.U(8);
  const uint32_t count = static_cast<uint32_t>(reader.U(4));
  if (count == 0 || count > kMaxHulls)
    reader.Fail("implausible hull count " + std::to_string(count));
  std::vector<HullPoints> hulls(count);
  for (HullPoints& hull : hulls) {
    const uint32_t n = static_cast<uint32_t>(reader.U(4));
    if (n < 4 || n > kMaxPointsPerHull) reader.Fail("implausible point count " + std::to_string(n));
    if (reader.pos() + size_t{n} * 24 + 8 > data.size()) reader.Fail("truncated");
    hull.resize(n);
    for (Eigen::Vector3d& p : hull) {
      for (int i = 0; i < 3; ++i) p[i] = reader.Double();
    }
  }
  if (reader.pos() + 8 != data.size()) reader.Fail("trailing bytes after the last hull");
  if (key) *key = file_key;
  return hulls;
}

std::vector<HullPoints> DecomposeConvexCached(const TriangleMesh& mesh,
                                              const ConvexDecompositionOptions& options,
                                              const std::string& cache_path) {
  if (cache_path.empty()) return DecomposeConvex(mesh, options);
  const uint64_t key = DecompositionKey(mesh, options);
  if (FileExists(cache_path)) {
    try {
      uint64_t file_key = 0;
      std::vector<HullPoints> hulls = LoadHulls(cache_path, &file_key);
      if (file_key == key) return hulls;
    } catch (const InputError&) {
      // A corrupt cache is recomputed and overwritten below.
    }
  }
  std::vector<HullPoints> hulls = DecomposeConvex(mesh, options);
  SaveHulls(cache_path, hulls, key);
  return hulls;
}

}  // namespace gf
