#include "core/observation_file.h"

#include "core/errors.h"
#include "core/file_utils.h"
#include "core/hdf5_utils.h"
#include "core/transform.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <stdexcept>

namespace gf {
namespace {

constexpr const char* kGroup = "observations/";
constexpr int32_t kFormatVersion = 1;
// One cloud per chunk row: a reader that takes one random cloud reads one chunk.
constexpr H5Chunking kCloudChunks{1, 0};
constexpr H5Chunking kLabelChunks{1, 1};

std::string Name(const char* field) { return std::string(kGroup) + field; }

void WriteAll(const ObservationSet& set, H5Writer& w) {
  const hsize_t c = set.size();
  const hsize_t n = set.points_per_cloud();
  const hsize_t v = set.views_per_cloud();
  w.Group("observations");
  w.Scalar(Name("format_version"), kFormatVersion);
  w.String(Name("object_id"), set.object_id);
  w.String(Name("part_names"), nlohmann::json(set.part_names).dump());
  w.Group(Name("camera"));
  w.Scalar(Name("camera/width"), static_cast<int32_t>(set.camera.width));
  w.Scalar(Name("camera/height"), static_cast<int32_t>(set.camera.height));
  w.Scalar(Name("camera/fx"), set.camera.fx);
  w.Scalar(Name("camera/fy"), set.camera.fy);
  w.Scalar(Name("camera/cx"), set.camera.cx);
  w.Scalar(Name("camera/cy"), set.camera.cy);

  std::vector<float> points;
  std::vector<int32_t> labels;
  std::vector<double> poses;
  points.reserve(c * n * 3);
  labels.reserve(c * n);
  poses.reserve(c * v * 16);
  for (const ObservedCloud& cloud : set.clouds) {
    for (const Eigen::Vector3f& p : cloud.points_obj)
      points.insert(points.end(), {p.x(), p.y(), p.z()});
    labels.insert(labels.end(), cloud.part_labels.begin(), cloud.part_labels.end());
    for (const Eigen::Matrix4d& T : cloud.T_obj_camera) {
      for (int row = 0; row < 4; ++row) {
        for (int col = 0; col < 4; ++col) poses.push_back(T(row, col));
      }
    }
  }
  w.Array(Name("points"), points.data(), {c, n, 3}, H5T_IEEE_F32LE, kCloudChunks);
  w.Array(Name("part_labels"), labels.data(), {c, n}, H5T_STD_I32LE, kLabelChunks);
  w.Array(Name("T_obj_camera"), poses.data(), {c, v, 4, 4}, H5T_IEEE_F64LE, kCloudChunks);
  w.Scalar(Name("seed"), set.seed);
  w.String(Name("options"), set.options_json);
  w.String(Name("producer"), set.producer);
}

ObservationSet ReadAll(const H5Reader& r) {
  ObservationSet set;
  if (!r.Has("observations")) r.Fail("observations", "missing: not an observation file");
  const double version = r.Scalar(Name("format_version"));
  if (version != kFormatVersion) {
    r.Fail(Name("format_version"),
           "expected " + std::to_string(kFormatVersion) + ", found " + std::to_string(version));
  }
  set.object_id = r.String(Name("object_id"));
  const std::string names_text = r.String(Name("part_names"));
  const nlohmann::json names = nlohmann::json::parse(names_text, nullptr, false);
  if (!names.is_array()) r.Fail(Name("part_names"), "expected a JSON array of strings");
  for (const auto& name : names) {
    if (!name.is_string()) r.Fail(Name("part_names"), "expected a JSON array of strings");
    set.part_names.push_back(name.get<std::string>());
  }
  set.camera.width = static_cast<int>(r.Scalar(Name("camera/width")));
  set.camera.height = static_cast<int>(r.Scalar(Name("camera/height")));
  set.camera.fx = r.Scalar(Name("camera/fx"));
  set.camera.fy = r.Scalar(Name("camera/fy"));
  set.camera.cx = r.Scalar(Name("camera/cx"));
  set.camera.cy = r.Scalar(Name("camera/cy"));

  std::vector<hsize_t> shape;
  const std::vector<double> points = r.Doubles(Name("points"), &shape);
  if (shape.size() != 3 || shape[2] != 3) {
    r.Fail(Name("points"), "expected shape CxNx3, found " + H5ShapeText(shape));
  }
  const hsize_t c = shape[0], n = shape[1];
  const std::vector<int64_t> labels = r.Integers(Name("part_labels"), &shape);
  if (shape != std::vector<hsize_t>{c, n}) {
    r.Fail(
        Name("part_labels"),
        "expected shape " + H5ShapeText({c, n}) + " (one per point), found " + H5ShapeText(shape));
  }
  const std::vector<double> poses = r.Doubles(Name("T_obj_camera"), &shape);
  if (shape.size() != 4 || shape[0] != c || shape[2] != 4 || shape[3] != 4) {
    r.Fail(Name("T_obj_camera"),
           "expected shape " + std::to_string(c) + "xVx4x4, found " + H5ShapeText(shape));
  }
  const hsize_t v = shape[1];
  set.clouds.resize(c);
  for (hsize_t i = 0; i < c; ++i) {
    ObservedCloud& cloud = set.clouds[i];
    cloud.points_obj.resize(n);
    cloud.part_labels.resize(n);
    for (hsize_t k = 0; k < n; ++k) {
      const double* p = &points[(i * n + k) * 3];
      cloud.points_obj[k] = Eigen::Vector3d(p[0], p[1], p[2]).cast<float>();
      const int64_t label = labels[i * n + k];
      if (label < -1 || label >= static_cast<int64_t>(set.part_names.size())) {
        r.Fail(Name("part_labels"),
               "entry " + std::to_string(i * n + k) + " is " + std::to_string(label) +
                   "; expected -1 or an index into part_names");
      }
      cloud.part_labels[k] = static_cast<int32_t>(label);
    }
    for (hsize_t j = 0; j < v; ++j) {
      Eigen::Matrix4d T;
      for (int e = 0; e < 16; ++e) T(e / 4, e % 4) = poses[(i * v + j) * 16 + e];
      cloud.T_obj_camera.push_back(T);
    }
  }
  const std::vector<int64_t> seed = r.Integers(Name("seed"), &shape);
  if (seed.size() != 1 || shape.size() > 1) {
    r.Fail(Name("seed"), "expected one integer, found shape " + H5ShapeText(shape));
  }
  set.seed = static_cast<uint64_t>(seed[0]);
  set.options_json = r.String(Name("options"));
  set.producer = r.String(Name("producer"));
  return set;
}

}  // namespace

void ObservationSet::Check() const {
  const auto fail = [](const std::string& field, const std::string& what) {
    throw std::invalid_argument("observations: " + field + ": " + what);
  };
  if (camera.width < 1 || camera.height < 1) fail("camera", "width and height must be >= 1");
  if (!(camera.fx > 0) || !(camera.fy > 0) || !std::isfinite(camera.cx) ||
      !std::isfinite(camera.cy)) {
    fail("camera", "expected fx, fy > 0 and finite cx, cy");
  }
  for (const std::string& name : part_names) {
    if (name.find('\0') != std::string::npos) fail("part_names", "a name holds a NUL byte");
  }
  for (size_t i = 0; i < clouds.size(); ++i) {
    const ObservedCloud& cloud = clouds[i];
    const std::string where = "clouds[" + std::to_string(i) + "]";
    if (cloud.points_obj.size() != points_per_cloud()) {
      fail(where,
           "has " + std::to_string(cloud.points_obj.size()) + " points, clouds[0] has " +
               std::to_string(points_per_cloud()));
    }
    if (cloud.part_labels.size() != cloud.points_obj.size())
      fail(where, "one part label per point");
    if (cloud.T_obj_camera.size() != views_per_cloud())
      fail(where, "view count differs from clouds[0]");
    for (const Eigen::Vector3f& p : cloud.points_obj) {
      if (!p.allFinite()) fail(where, "a point is not finite");
    }
    for (int32_t label : cloud.part_labels) {
      if (label < -1 || label >= static_cast<int32_t>(part_names.size())) {
        fail(where, "part label " + std::to_string(label) + " is not -1 or a part index");
      }
    }
    for (const Eigen::Matrix4d& T : cloud.T_obj_camera) {
      if (!IsRigidTransform(T)) fail(where, "a camera pose is not a rigid transform");
    }
  }
}

void WriteObservationFile(const std::string& path, const ObservationSet& set) {
  WriteH5FileAtomically(path, set, WriteAll);
}

ObservationSet ReadObservationFile(const std::string& path) {
  return ReadH5FileChecked(path, ReadAll);
}

}  // namespace gf
