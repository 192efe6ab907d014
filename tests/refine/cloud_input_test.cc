#include "refine/cloud_input.h"

#include "core/errors.h"
#include "core/file_utils.h"
#include "core/rng.h"

#include "common/mutations.h"
#include "common/temp_dir.h"
#include <gtest/gtest.h>

#include <cstring>
#include <limits>

namespace gf {
namespace {

// The message of the InputError `load` throws ("" when it throws none).
template <typename F>
std::string ErrorOf(F load) {
  try {
    load();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

std::string BinaryPcd(const std::vector<Eigen::Vector3f>& points, size_t keep_bytes) {
  std::string out =
      "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n"
      "WIDTH " +
      std::to_string(points.size()) +
      "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\n"
      "POINTS " +
      std::to_string(points.size()) + "\nDATA binary\n";
  std::string data(points.size() * 12, '\0');
  for (size_t i = 0; i < points.size(); ++i) std::memcpy(&data[12 * i], points[i].data(), 12);
  return out + data.substr(0, keep_bytes);
}

TEST(LoadObjectCloud, RandomBytesAreNotACloud) {
  const std::string dir = FreshTempDir("cloud_input_garbage");
  Rng rng(7, 0, 0);
  for (int trial = 0; trial < 20; ++trial) {
    std::string bytes(static_cast<size_t>(rng.UniformInt(0, 5000)), '\0');
    for (char& c : bytes) c = static_cast<char>(rng.UniformInt(0, 255));
    if (trial % 2 == 1) bytes = "VERSION 0.7\nFIELDS x y z\n" + bytes;  // a header that breaks off
    for (const char* extension : {"pcd", "ply"}) {
      const std::string path = dir + "/garbage." + extension;
      WriteFileAtomically(path, bytes);
      const std::string error = ErrorOf([&] { LoadObjectCloud(path, 0); });
      EXPECT_NE(error.find(path), std::string::npos) << error;
      EXPECT_NE(error.find(std::string("not a ") + (extension[1] == 'c' ? "PCD" : "PLY")),
                std::string::npos)
          << error;
    }
  }
}

TEST(LoadObjectCloud, PcdHeaderAndSizeAreChecked) {
  const std::string dir = FreshTempDir("cloud_input_header");
  const std::vector<Eigen::Vector3f> points = {{0, 0, 0}, {0.01f, 0, 0}, {0, 0.01f, 0}};
  WriteFileAtomically(dir + "/ok.pcd", BinaryPcd(points, 36));
  EXPECT_EQ(LoadObjectCloud(dir + "/ok.pcd", 0).points.size(), 3u);
  WriteFileAtomically(dir + "/short.pcd", BinaryPcd(points, 30));
  EXPECT_NE(ErrorOf([&] { LoadObjectCloud(dir + "/short.pcd", 0); }).find("expected 36 bytes"),
            std::string::npos);
  std::string no_points = BinaryPcd(points, 36);
  no_points.replace(no_points.find("POINTS"), 6, "PIONTS");
  WriteFileAtomically(dir + "/no_points.pcd", no_points);
  EXPECT_NE(ErrorOf([&] { LoadObjectCloud(dir + "/no_points.pcd", 0); }).find("field 'POINTS'"),
            std::string::npos);
  std::string bad_size = BinaryPcd(points, 36);
  bad_size.replace(bad_size.find("SIZE 4 4 4"), 10, "SIZE 4 4 3");
  WriteFileAtomically(dir + "/bad_size.pcd", bad_size);
  EXPECT_NE(ErrorOf([&] { LoadObjectCloud(dir + "/bad_size.pcd", 0); }).find("field 'z'"),
            std::string::npos);
  WriteFileAtomically(dir + "/no_vertex.ply", "ply\nformat ascii 1.0\nend_header\n");
  EXPECT_NE(ErrorOf([&] { LoadObjectCloud(dir + "/no_vertex.ply", 0); }).find("element vertex"),
            std::string::npos);
}

TEST(LoadObjectCloud, NonFinitePointsAreRemovedAndCounted) {
  const std::string dir = FreshTempDir("cloud_input_nan");
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  std::vector<Eigen::Vector3f> points;
  std::vector<int32_t> labels;
  for (int i = 0; i < 10; ++i) {
    points.emplace_back(0.01f * i, 0, 0);
    labels.push_back(i % 2);
  }
  points[2].x() = nan;
  points[5].z() = inf;
  points[9].y() = nan;
  WritePcdWithLabels(dir + "/dropout.pcd", points, labels);
  const ObjectCloud cloud = LoadObjectCloud(dir + "/dropout.pcd", 0, {"a", "b"});
  EXPECT_EQ(cloud.removed_non_finite, 3);
  ASSERT_EQ(cloud.points.size(), 7u);
  ASSERT_EQ(cloud.labels.size(), 7u);
  EXPECT_FLOAT_EQ(cloud.points[2].x(), 0.03f);  // point 3 moved up
  EXPECT_EQ(cloud.labels[2], 1);
  for (Eigen::Vector3f& p : points) p.x() = nan;
  WritePcdWithLabels(dir + "/all_nan.pcd", points, labels);
  EXPECT_NE(ErrorOf([&] { LoadObjectCloud(dir + "/all_nan.pcd", 0); }).find("all 10 points"),
            std::string::npos);
}

// Mutated clouds and grasp lists (issue 19): binary and ASCII PCD, PLY, CSV and JSON grasps each
// end in a cloud (or poses) or an error naming the file, never a crash.
TEST(LoadObjectCloud, MutatedFilesEndInACloudOrAClearError) {
  const std::string dir = FreshTempDir("cloud_input_mutations");
  Rng rng(5);
  std::vector<Eigen::Vector3f> points;
  std::vector<int32_t> labels;
  for (int i = 0; i < 64; ++i) {
    points.emplace_back(rng.Uniform(), rng.Uniform(), rng.Uniform());
    labels.push_back(static_cast<int32_t>(i % 2));
  }
  WriteFileAtomically(dir + "/binary.pcd", BinaryPcd(points, points.size() * 12));
  WritePcdWithLabels(dir + "/ascii.pcd", points, labels);
  std::string ply =
      "ply\nformat ascii 1.0\nelement vertex 64\nproperty float x\n"
      "property float y\nproperty float z\nend_header\n";
  for (const Eigen::Vector3f& p : points)
    ply += std::to_string(p.x()) + " " + std::to_string(p.y()) + " " + std::to_string(p.z()) + "\n";
  WriteFileAtomically(dir + "/cloud.ply", ply);
  int refused = 0;
  for (const std::string seed : {"binary.pcd", "ascii.pcd", "cloud.ply"}) {
    const std::string mutated = dir + "/mutated." + LowerExtension(seed);
    refused += testing::RunMutations(dir + "/" + seed, mutated, 200, [](const std::string& p) {
                 LoadObjectCloud(p, 0);
               }).refused;
  }
  EXPECT_GT(refused, 100);
  std::string csv = "# T_obj_grasp, row-major\n";
  std::string json = "[";
  for (int g = 0; g < 3; ++g) {
    csv += "1,0,0,0.01,0,1,0,0.02,0,0,1,0.03,0,0,0,1\n";
    json += std::string(g ? "," : "") + "[[1,0,0,0.01],[0,1,0,0],[0,0,1,0.1],[0,0,0,1]]";
  }
  WriteFileAtomically(dir + "/grasps.csv", csv);
  WriteFileAtomically(dir + "/grasps.json", json + "]");
  for (const std::string seed : {"grasps.csv", "grasps.json"}) {
    const std::string mutated = dir + "/mutated_grasps." + LowerExtension(seed);
    testing::RunMutations(
        dir + "/" + seed, mutated, 200, [](const std::string& p) { ReadInitialGrasps(p); });
  }
}

}  // namespace
}  // namespace gf
