#include "core/depth_image.h"

#include "core/errors.h"
#include "core/file_utils.h"
#include "core/json_utils.h"

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <stdexcept>

namespace gf {
namespace {

uint32_t BigEndian32(const unsigned char* p) {
  return (uint32_t{p[0]} << 24) | (uint32_t{p[1]} << 16) | (uint32_t{p[2]} << 8) | uint32_t{p[3]};
}

// The PNG signature and its IHDR chunk (size, 16-bit greyscale) checked against the camera, so that
// a damaged or foreign file is refused with a reason before OpenCV decodes it.
void CheckDepthPngHeader(const std::string& path, const CameraIntrinsics& camera) {
  std::string head(33, '\0');
  std::ifstream in(path, std::ios::binary);
  in.read(&head[0], static_cast<std::streamsize>(head.size()));
  head.resize(static_cast<size_t>(std::max<std::streamsize>(in.gcount(), 0)));
  static const char kSignature[] = "\x89PNG\r\n\x1a\n";
  if (head.size() < 33 || head.compare(0, 8, kSignature, 8) != 0 ||
      head.compare(12, 4, "IHDR") != 0) {
    throw InputError(path + ": not a PNG file (no PNG signature and IHDR header)");
  }
  const auto* bytes = reinterpret_cast<const unsigned char*>(head.data());
  const uint32_t width = BigEndian32(bytes + 16), height = BigEndian32(bytes + 20);
  const int bit_depth = bytes[24], colour_type = bytes[25];
  if (bit_depth != 16 || colour_type != 0) {
    throw InputError(path + ": expected a 16-bit single-channel depth PNG in millimetres, got " +
                     std::to_string(bit_depth) + "-bit PNG colour type " +
                     std::to_string(colour_type));
  }
  if (width != static_cast<uint32_t>(camera.width) ||
      height != static_cast<uint32_t>(camera.height)) {
    throw InputError(path + ": the image is " + std::to_string(width) + "x" +
                     std::to_string(height) + " pixels, the camera's intrinsics " +
                     std::to_string(camera.width) + "x" + std::to_string(camera.height));
  }
}

}  // namespace

void WriteDepthPng(const std::string& path,
                   const CameraIntrinsics& camera,
                   const std::vector<Eigen::Vector3f>& points_camera) {
  cv::Mat depth_mm(camera.height, camera.width, CV_16UC1, cv::Scalar(0));
  for (const Eigen::Vector3f& p : points_camera) {
    if (!p.allFinite() || !(p.z() > 0.0f)) continue;
    const long u = std::lround(camera.cx + camera.fx * p.x() / p.z());
    const long v = std::lround(camera.cy + camera.fy * p.y() / p.z());
    if (u < 0 || v < 0 || u >= camera.width || v >= camera.height) continue;
    const double mm = std::min(std::round(1000.0 * p.z()), 65535.0);
    uint16_t& pixel = depth_mm.at<uint16_t>(static_cast<int>(v), static_cast<int>(u));
    if (mm >= 1.0 && (pixel == 0 || mm < pixel)) pixel = static_cast<uint16_t>(mm);
  }
  std::vector<uchar> encoded;
  if (!cv::imencode(".png", depth_mm, encoded)) {
    throw std::runtime_error(path + ": OpenCV could not encode the depth image");
  }
  WriteFileAtomically(path, std::string(encoded.begin(), encoded.end()));
}

std::vector<Eigen::Vector3f> ReadDepthPng(const std::string& path,
                                          const CameraIntrinsics& camera,
                                          int64_t* missing) {
  if (!FileExists(path)) throw InputError(path + ": no such depth image");
  CheckDepthPngHeader(path, camera);  // before the decoder allocates what the header claims
  const cv::Mat image = cv::imread(path, cv::IMREAD_UNCHANGED);
  if (image.empty()) throw InputError(path + ": not an image OpenCV can read");
  if (image.type() != CV_16UC1) {
    throw InputError(path + ": expected a 16-bit single-channel depth PNG in millimetres, got " +
                     std::to_string(image.channels()) + " channel(s) of " +
                     std::to_string(8 * static_cast<int>(image.elemSize1())) + " bits");
  }
  if (image.cols != camera.width || image.rows != camera.height) {
    throw InputError(path + ": the image is " + std::to_string(image.cols) + "x" +
                     std::to_string(image.rows) + " pixels, the camera's intrinsics " +
                     std::to_string(camera.width) + "x" + std::to_string(camera.height));
  }
  std::vector<Eigen::Vector3f> points;
  int64_t without = 0;
  for (int v = 0; v < image.rows; ++v) {
    for (int u = 0; u < image.cols; ++u) {
      const uint16_t mm = image.at<uint16_t>(v, u);
      if (mm == 0) {
        ++without;
        continue;
      }
      const double z = 0.001 * mm;
      points.emplace_back(static_cast<float>((u - camera.cx) * z / camera.fx),
                          static_cast<float>((v - camera.cy) * z / camera.fy),
                          static_cast<float>(z));
    }
  }
  if (missing != nullptr) *missing = without;
  return points;
}

void WriteCameraJson(const std::string& path,
                     const CameraIntrinsics& camera,
                     const std::optional<Eigen::Matrix4d>& T_obj_camera) {
  nlohmann::json json = {{"width", camera.width},
                         {"height", camera.height},
                         {"fx", camera.fx},
                         {"fy", camera.fy},
                         {"cx", camera.cx},
                         {"cy", camera.cy},
                         {"depth_unit", 0.001}};
  if (T_obj_camera) {
    json["T_obj_camera"] = nlohmann::json::array();
    for (int r = 0; r < 4; ++r) {
      json["T_obj_camera"].push_back({(*T_obj_camera)(r, 0),
                                      (*T_obj_camera)(r, 1),
                                      (*T_obj_camera)(r, 2),
                                      (*T_obj_camera)(r, 3)});
    }
  }
  WriteJsonFile(path, json);
}

CameraIntrinsics ReadCameraJson(const std::string& path) {
  const nlohmann::json json = ReadJsonFile(path);
  const JsonObject root(json, path);
  root.RejectUnknownKeys({"width", "height", "fx", "fy", "cx", "cy", "depth_unit", "T_obj_camera"});
  CameraIntrinsics camera;
  const int64_t width = root.Integer("width"), height = root.Integer("height");
  if (width < 1 || width > 100000) root.Fail("width", "expected a positive pixel count");
  if (height < 1 || height > 100000) root.Fail("height", "expected a positive pixel count");
  camera.width = static_cast<int>(width);
  camera.height = static_cast<int>(height);
  camera.fx = root.PositiveNumber("fx");
  camera.fy = root.PositiveNumber("fy");
  camera.cx = root.Number("cx");
  camera.cy = root.Number("cy");
  if (root.Has("depth_unit") && std::abs(root.Number("depth_unit") - 0.001) > 1e-12) {
    root.Fail("depth_unit", "expected 0.001 (depth images in millimetres)");
  }
  return camera;
}

}  // namespace gf
