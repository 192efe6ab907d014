#include "datagen/convex_decomposition.h"

#include "core/file_utils.h"
#include "core/json_utils.h"
#include "datasets/procedural.h"

#include "common/test_meshes.h"
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <string>

namespace gf {
namespace {

TriangleMesh Box(const Eigen::Vector3d& size) { return testing::MakeBox(size); }

std::string TempPath(const std::string& name) {
  return ::testing::TempDir() + "/gf_convex_decomposition_" + name;
}

// Every hull point lies within `tolerance` of the mesh's bounding box.
void ExpectInsideBounds(const std::vector<HullPoints>& hulls,
                        const TriangleMesh& mesh,
                        double tolerance) {
  const MassProperties props = ComputeMassProperties(mesh);
  for (const HullPoints& hull : hulls) {
    for (const Eigen::Vector3d& p : hull) {
      EXPECT_TRUE((p.array() >= props.bbox_min.array() - tolerance).all() &&
                  (p.array() <= props.bbox_max.array() + tolerance).all())
          << p.transpose();
    }
  }
}

TEST(ConvexDecomposition, BoxGivesOneHull) {
  const TriangleMesh box = Box(Eigen::Vector3d(0.04, 0.05, 0.08));
  const std::vector<HullPoints> hulls = DecomposeConvex(box, ConvexDecompositionOptions());
  ASSERT_EQ(hulls.size(), 1u);
  EXPECT_EQ(hulls[0].size(), 8u);
  ExpectInsideBounds(hulls, box, 1e-9);
}

TEST(ConvexDecomposition, ProceduralBoxAndCylinderGiveOneHull) {
  for (ObjectCategory category : {ObjectCategory::kBox, ObjectCategory::kCylinder}) {
    const TriangleMesh mesh = GenerateProceduralObject(category, 3, {}).mesh;
    const std::vector<HullPoints> hulls = DecomposeConvex(mesh, ConvexDecompositionOptions());
    EXPECT_EQ(hulls.size(), 1u) << ToString(category);
    ExpectInsideBounds(hulls, mesh, 1e-9);
  }
}

TEST(ConvexDecomposition, MugGivesSeveralHulls) {
  const TriangleMesh mug = GenerateProceduralObject(ObjectCategory::kMug, 1, {}).mesh;
  ConvexDecompositionOptions options;
  const std::vector<HullPoints> hulls = DecomposeConvex(mug, options);
  EXPECT_GE(hulls.size(), 3u);
  EXPECT_LE(hulls.size(), static_cast<size_t>(options.max_hulls));
  for (const HullPoints& hull : hulls) {
    EXPECT_GE(hull.size(), 4u);
    EXPECT_LE(hull.size(), static_cast<size_t>(options.max_vertices_per_hull));
  }
  ExpectInsideBounds(hulls, mug, 1e-9);

  options.max_hulls = 2;
  EXPECT_LE(DecomposeConvex(mug, options).size(), 2u);
}

TEST(ConvexDecomposition, Deterministic) {
  const TriangleMesh mug = GenerateProceduralObject(ObjectCategory::kMug, 2, {}).mesh;
  const std::vector<HullPoints> a = DecomposeConvex(mug, ConvexDecompositionOptions());
  const std::vector<HullPoints> b = DecomposeConvex(mug, ConvexDecompositionOptions());
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a[i].size(), b[i].size());
    for (size_t j = 0; j < a[i].size(); ++j) EXPECT_EQ(a[i][j], b[i][j]);
  }
}

TEST(ConvexDecomposition, DegenerateMeshThrows) {
  TriangleMesh flat;
  flat.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  flat.faces = {{0, 1, 2}};
  EXPECT_THROW(DecomposeConvex(flat, ConvexDecompositionOptions()), std::runtime_error);
  EXPECT_THROW(DecomposeConvex(TriangleMesh(), ConvexDecompositionOptions()), std::runtime_error);
}

TEST(ConvexDecomposition, OptionsAreChecked) {
  ConvexDecompositionOptions options;
  options.max_hulls = 0;
  EXPECT_THROW(options.Check(), OptionError);
  options = ConvexDecompositionOptions();
  options.concavity = -1;
  EXPECT_THROW(options.Check(), OptionError);
}

TEST(ConvexDecomposition, SaveLoadRoundTrip) {
  const TriangleMesh mug = GenerateProceduralObject(ObjectCategory::kMug, 1, {}).mesh;
  const std::vector<HullPoints> hulls = DecomposeConvex(mug, ConvexDecompositionOptions());
  const std::string path = TempPath("roundtrip.hulls");
  SaveHulls(path, hulls, 1234);
  uint64_t key = 0;
  const std::vector<HullPoints> loaded = LoadHulls(path, &key);
  EXPECT_EQ(key, 1234u);
  ASSERT_EQ(loaded.size(), hulls.size());
  for (size_t i = 0; i < hulls.size(); ++i) EXPECT_EQ(loaded[i], hulls[i]);
  std::remove(path.c_str());
}

TEST(ConvexDecomposition, CorruptCacheIsAnInputError) {
  const std::vector<HullPoints> hulls =
      DecomposeConvex(Box(Eigen::Vector3d(0.1, 0.1, 0.1)), ConvexDecompositionOptions());
  const std::string path = TempPath("corrupt.hulls");
  SaveHulls(path, hulls);
  std::string data = ReadFileToString(path);

  std::string flipped = data;
  flipped[flipped.size() / 2] ^= 0x10;
  WriteFileAtomically(path, flipped);
  EXPECT_THROW(LoadHulls(path), InputError);

  WriteFileAtomically(path, data.substr(0, data.size() - 9));
  EXPECT_THROW(LoadHulls(path), InputError);

  WriteFileAtomically(path, "not a hull file at all");
  try {
    LoadHulls(path);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos);
  }
  std::remove(path.c_str());
  EXPECT_THROW(LoadHulls(path), InputError);  // missing
}

TEST(ConvexDecomposition, CachedDecompositionIsReusedAndInvalidated) {
  const TriangleMesh box = Box(Eigen::Vector3d(0.04, 0.05, 0.08));
  const std::string path = TempPath("cached.hulls");
  std::remove(path.c_str());
  ConvexDecompositionOptions options;
  const std::vector<HullPoints> first = DecomposeConvexCached(box, options, path);
  ASSERT_TRUE(FileExists(path));
  uint64_t key = 0;
  LoadHulls(path, &key);
  EXPECT_EQ(key, DecompositionKey(box, options));
  EXPECT_EQ(DecomposeConvexCached(box, options, path), first);

  // A corrupt or stale cache is recomputed and rewritten.
  WriteFileAtomically(path, "garbage");
  EXPECT_EQ(DecomposeConvexCached(box, options, path), first);
  options.max_vertices_per_hull = 16;
  EXPECT_NE(DecompositionKey(box, options), key);
  DecomposeConvexCached(box, options, path);
  LoadHulls(path, &key);
  EXPECT_EQ(key, DecompositionKey(box, options));
  std::remove(path.c_str());
}

}  // namespace
}  // namespace gf
