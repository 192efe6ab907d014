#include "datagen/convex_decomposition.h"

#include <HACD/hacdHACD.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <mutex>
#include <stdexcept>

#include "core/file_utils.h"
#include "core/json_utils.h"

namespace gf {
namespace {

constexpr char kMagic[8] = {'G', 'F', 'H', 'U', 'L', 'L', 'S', '\0'};
constexpr uint32_t kFormatVersion = 1;
// Far above anything HACD produces; a count beyond it means a corrupt file, not a big object.
constexpr uint32_t kMaxHulls = 1 << 16;
constexpr uint32_t kMaxPointsPerHull = 1 << 16;
// HACD normalises the mesh so that its bounding-box diagonal is 2 * scale.
constexpr double kHacdScale = 1000.0;

// HACD::Compute writes the library globals gCancelRequest and HACD::iteration, so two decompositions
// on different threads would race. Decomposition runs once per object, so serialising costs little.
std::mutex& HacdMutex() {
  static std::mutex mutex;
  return mutex;
}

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

// Merges bit-identical vertices: HACD builds its dual graph from shared vertex indices, and a mesh
// with split vertices would fall apart into one cluster per triangle.
void WeldExact(const TriangleMesh& mesh,
               std::vector<HACD::Vec3<HACD::Real>>* points,
               std::vector<HACD::Vec3<long>>* triangles) {
  auto less = [](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    return std::lexicographical_compare(a.data(), a.data() + 3, b.data(), b.data() + 3);
  };
  std::map<Eigen::Vector3d, long, decltype(less)> index_of(less);
  std::vector<long> remap(mesh.vertices.size());
  for (size_t i = 0; i < mesh.vertices.size(); ++i) {
    const Eigen::Vector3d& v = mesh.vertices[i];
    auto [it, inserted] = index_of.emplace(v, static_cast<long>(points->size()));
    if (inserted) points->emplace_back(v.x(), v.y(), v.z());
    remap[i] = it->second;
  }
  for (const Eigen::Vector3i& f : mesh.faces) {
    const long a = remap[f[0]], b = remap[f[1]], c = remap[f[2]];
    if (a == b || b == c || a == c) continue;  // degenerate after welding
    triangles->emplace_back(a, b, c);
  }
}

double HullVolume(const std::vector<HACD::Vec3<HACD::Real>>& points,
                  const std::vector<HACD::Vec3<long>>& triangles) {
  // ICHull's triangle orientation is not documented; the absolute value makes it irrelevant.
  const HACD::Vec3<HACD::Real>& o = points[0];
  double six_volume = 0.0;
  for (const auto& t : triangles) {
    const auto a = points[t.X()] - o, b = points[t.Y()] - o, c = points[t.Z()] - o;
    six_volume += a * (b ^ c);
  }
  return std::abs(six_volume) / 6.0;
}

struct HacdHull {
  HullPoints points;
  double volume = 0.0;
};

// One HACD run. `min_clusters` and `hacd_concavity` are in HACD's own (normalised) terms.
std::vector<HacdHull> RunHacd(const std::vector<HACD::Vec3<HACD::Real>>& points,
                              const std::vector<HACD::Vec3<long>>& triangles,
                              const ConvexDecompositionOptions& options,
                              size_t min_clusters,
                              double hacd_concavity) {
  // HACD normalises and denormalises the points in place.
  std::vector<HACD::Vec3<HACD::Real>> work = points;
  std::vector<HACD::Vec3<long>> work_triangles = triangles;
  HACD::HACD hacd;
  hacd.SetPoints(work.data());
  hacd.SetNPoints(work.size());
  hacd.SetTriangles(work_triangles.data());
  hacd.SetNTriangles(work_triangles.size());
  hacd.SetScaleFactor(kHacdScale);
  hacd.SetNClusters(min_clusters);
  hacd.SetConcavity(hacd_concavity);
  hacd.SetNVerticesPerCH(static_cast<size_t>(options.max_vertices_per_hull));
  hacd.SetCompacityWeight(options.compacity_weight);
  hacd.SetVolumeWeight(options.volume_weight);
  // The extra distance points need a ray cast per face against every face (quadratic).
  hacd.SetAddExtraDistPoints(false);
  hacd.SetAddNeighboursDistPoints(false);
  hacd.SetAddFacesPoints(false);
  {
    std::lock_guard<std::mutex> lock(HacdMutex());
    if (!hacd.Compute(/*fullCH=*/false, /*exportDistPoints=*/false)) {
      throw std::runtime_error("HACD failed to decompose the mesh");
    }
  }
  std::vector<HacdHull> hulls;
  for (size_t c = 0; c < hacd.GetNClusters(); ++c) {
    const size_t np = hacd.GetNPointsCH(c);
    const size_t nt = hacd.GetNTrianglesCH(c);
    if (np < 4 || nt < 4) continue;  // flat or degenerate cluster: no volume to collide with
    std::vector<HACD::Vec3<HACD::Real>> hull_points(np);
    std::vector<HACD::Vec3<long>> hull_triangles(nt);
    if (!hacd.GetCH(c, hull_points.data(), hull_triangles.data())) continue;
    HacdHull hull;
    hull.volume = HullVolume(hull_points, hull_triangles);
    for (const auto& p : hull_points) hull.points.emplace_back(p.X(), p.Y(), p.Z());
    hulls.push_back(std::move(hull));
  }
  return hulls;
}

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

void ConvexDecompositionOptions::Check() const {
  CheckOption(max_hulls >= 1 && max_hulls <= 256, "decomp_max_hulls", "an integer in [1, 256]");
  CheckOption(std::isfinite(concavity) && concavity > 0.0 && concavity < 1.0, "decomp_concavity",
              "a length in (0, 1) m");
  CheckOption(max_vertices_per_hull >= 4 && max_vertices_per_hull <= 1024,
              "decomp_max_vertices_per_hull", "an integer in [4, 1024]");
  CheckOption(compacity_weight >= 0.0 && compacity_weight <= 10.0, "decomp_compacity_weight",
              "a weight in [0, 10]");
  CheckOption(volume_weight >= 0.0 && volume_weight <= 10.0, "decomp_volume_weight",
              "a weight in [0, 10]");
  CheckOption(min_hull_volume_fraction >= 0.0 && min_hull_volume_fraction < 0.5,
              "decomp_min_hull_volume_fraction", "a fraction in [0, 0.5)");
}

void ConvexDecompositionOptions::Register(OptionRegistry* r) {
  r->Add("decomp_max_hulls", &max_hulls, "convex hulls per object, at most");
  r->Add("decomp_concavity", &concavity, "largest concavity a hull may hide, m");
  r->Add("decomp_max_vertices_per_hull", &max_vertices_per_hull, "points kept per hull");
  r->Add("decomp_compacity_weight", &compacity_weight, "HACD compactness weight (alpha)");
  r->Add("decomp_volume_weight", &volume_weight, "HACD volume weight (beta)");
  r->Add("decomp_min_hull_volume_fraction",
         &min_hull_volume_fraction,
         "drop hulls smaller than this fraction of the largest");
}

std::vector<HullPoints> DecomposeConvex(const TriangleMesh& mesh,
                                        const ConvexDecompositionOptions& options) {
  options.Check();
  std::vector<HACD::Vec3<HACD::Real>> points;
  std::vector<HACD::Vec3<long>> triangles;
  WeldExact(mesh, &points, &triangles);
  if (points.size() < 4 || triangles.size() < 4) {
    throw std::runtime_error("convex decomposition: the mesh has " + std::to_string(points.size()) +
                             " distinct vertices and " + std::to_string(triangles.size()) +
                             " usable triangles; a closed surface needs at least 4 of each");
  }
  Eigen::Vector3d lo = mesh.vertices[0], hi = mesh.vertices[0];
  for (const Eigen::Vector3d& v : mesh.vertices) {
    if (!v.allFinite()) throw std::runtime_error("convex decomposition: non-finite vertex");
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  const double diagonal = (hi - lo).norm();
  if (!(diagonal > 1e-6)) {
    throw std::runtime_error("convex decomposition: the mesh has no extent (diagonal " +
                             std::to_string(diagonal) + " m)");
  }

  const double hacd_concavity = options.concavity * 2.0 * kHacdScale / diagonal;
  std::vector<HacdHull> hulls = RunHacd(points, triangles, options, 1, hacd_concavity);
  if (hulls.size() > static_cast<size_t>(options.max_hulls)) {
    // Too concave for max_hulls at this concavity: let HACD merge greedily down to the cap.
    hulls = RunHacd(points,
                    triangles,
                    options,
                    static_cast<size_t>(options.max_hulls),
                    std::numeric_limits<double>::max());
  }
  double largest = 0.0;
  for (const HacdHull& h : hulls) largest = std::max(largest, h.volume);
  std::vector<HullPoints> result;
  for (HacdHull& h : hulls) {
    if (h.volume > options.min_hull_volume_fraction * largest && h.volume > 0.0) {
      result.push_back(std::move(h.points));
    }
  }
  if (result.empty()) {
    throw std::runtime_error("convex decomposition: HACD returned no hull with volume (" +
                             std::to_string(hulls.size()) + " degenerate clusters)");
  }
  if (result.size() > static_cast<size_t>(options.max_hulls)) {
    throw std::runtime_error("convex decomposition: HACD left " + std::to_string(result.size()) +
                             " hulls, more than decomp_max_hulls = " +
                             std::to_string(options.max_hulls));
  }
  return result;
}

uint64_t DecompositionKey(const TriangleMesh& mesh, const ConvexDecompositionOptions& options) {
  Fnv64 h;
  h.U64(kFormatVersion);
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
    stored |= static_cast<uint64_t>(static_cast<unsigned char>(data[data.size() - 8 + i])) << (8 * i);
  }
  if (stored != checksum.hash) reader.Fail("checksum mismatch (corrupted or truncated)");

  reader.U(8);  // the magic, checked above
  const uint32_t version = static_cast<uint32_t>(reader.U(4));
  if (version != kFormatVersion) reader.Fail("unsupported version " + std::to_string(version));
  const uint64_t file_key = reader.U(8);
  const uint32_t count = static_cast<uint32_t>(reader.U(4));
  if (count == 0 || count > kMaxHulls) reader.Fail("implausible hull count " + std::to_string(count));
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
