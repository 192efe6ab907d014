#include "refine/cloud_input.h"

#include "core/child_process.h"
#include "core/errors.h"
#include "core/file_utils.h"
#include "core/grasp_file.h"
#include "core/json_utils.h"
#include "core/observation_file.h"
#include "core/transform.h"

#include <pcl/PCLPointCloud2.h>
#include <pcl/conversions.h>
#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>
#include <pcl/point_types.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

namespace gf {
namespace {

std::string Stem(const std::string& path) { return std::filesystem::path(path).stem().string(); }

// Header lines of a PCD (up to DATA) or PLY (up to end_header) file, and the header's byte size.
// False when the file ends, or holds a NUL byte, before the header does.
bool ReadHeader(const std::string& bytes,
                const std::string& last_keyword,
                std::vector<std::vector<std::string>>* lines,
                size_t* header_bytes) {
  size_t begin = 0;
  while (begin < bytes.size() && begin < (1u << 20)) {
    const size_t end = bytes.find('\n', begin);
    if (end == std::string::npos) return false;
    const std::string line = bytes.substr(begin, end - begin);
    if (line.find('\0') != std::string::npos) return false;
    begin = end + 1;
    std::istringstream words(line);
    std::vector<std::string> tokens;
    for (std::string word; words >> word;) tokens.push_back(word);
    if (tokens.empty() || tokens[0][0] == '#') continue;
    lines->push_back(tokens);
    if (tokens[0] == last_keyword) {
      *header_bytes = begin;
      return true;
    }
  }
  return false;
}

int64_t ParseCount(const std::string& text) {
  char* end = nullptr;
  const long long value = std::strtoll(text.c_str(), &end, 10);
  return end == text.c_str() || *end != '\0' || value < 0 ? -1 : value;
}

// PCL's readers crash on some malformed files (random bytes end in a segmentation fault), so the
// header and the data size are checked first. Throws InputError naming the file and what was
// expected.
void CheckPcdHeader(const std::string& path, const std::string& bytes) {
  std::vector<std::vector<std::string>> lines;
  size_t header_bytes = 0;
  if (!ReadHeader(bytes, "DATA", &lines, &header_bytes)) {
    throw InputError(path + ": not a PCD file (expected a text header ending in a DATA line)");
  }
  std::map<std::string, std::vector<std::string>> fields;
  for (const auto& tokens : lines) {
    fields[tokens[0]] = std::vector<std::string>(tokens.begin() + 1, tokens.end());
  }
  for (const char* key : {"FIELDS", "SIZE", "TYPE", "WIDTH", "HEIGHT", "POINTS", "DATA"}) {
    if (!fields.count(key) || fields[key].empty()) {
      throw InputError(path + ": PCD header: field '" + key + "' is missing");
    }
  }
  const size_t n_fields = fields["FIELDS"].size();
  std::vector<std::string> counts =
      fields.count("COUNT") ? fields["COUNT"] : std::vector<std::string>(n_fields, "1");
  if (fields["SIZE"].size() != n_fields || fields["TYPE"].size() != n_fields ||
      counts.size() != n_fields) {
    throw InputError(path + ": PCD header: expected one SIZE, TYPE and COUNT per field of FIELDS");
  }
  int64_t point_bytes = 0;
  for (size_t f = 0; f < n_fields; ++f) {
    const int64_t size = ParseCount(fields["SIZE"][f]), count = ParseCount(counts[f]);
    const std::string& type = fields["TYPE"][f];
    if ((size != 1 && size != 2 && size != 4 && size != 8) || count < 1 || count > 1 << 20 ||
        (type != "F" && type != "I" && type != "U")) {
      throw InputError(path + ": PCD header: field '" + fields["FIELDS"][f] +
                       "': expected SIZE 1/2/4/8, TYPE F/I/U and COUNT >= 1");
    }
    point_bytes += size * count;
  }
  const int64_t width = ParseCount(fields["WIDTH"][0]), height = ParseCount(fields["HEIGHT"][0]);
  const int64_t points = ParseCount(fields["POINTS"][0]);
  if (width < 0 || height < 0 || points < 0 || points != width * height) {
    throw InputError(path + ": PCD header: expected POINTS = WIDTH x HEIGHT (non-negative)");
  }
  const std::string& data = fields["DATA"][0];
  const int64_t available = static_cast<int64_t>(bytes.size() - header_bytes);
  if (data == "binary") {
    if (available < points * point_bytes) {
      throw InputError(path + ": PCD data: expected " + std::to_string(points * point_bytes) +
                       " bytes of binary points, the file has " + std::to_string(available));
    }
  } else if (data == "binary_compressed") {
    if (available < 8) throw InputError(path + ": PCD data: the compressed block is missing");
  } else if (data != "ascii") {
    throw InputError(path + ": PCD header: DATA '" + data +
                     "': expected ascii, binary or binary_compressed");
  }
}

void CheckPlyHeader(const std::string& path, const std::string& bytes) {
  std::vector<std::vector<std::string>> lines;
  size_t header_bytes = 0;
  if (bytes.compare(0, 3, "ply") != 0 || !ReadHeader(bytes, "end_header", &lines, &header_bytes)) {
    throw InputError(path + ": not a PLY file (expected 'ply' and a header ending in end_header)");
  }
  bool format = false, vertex = false;
  for (const auto& tokens : lines) {
    format |= tokens[0] == "format" && tokens.size() >= 2 &&
              (tokens[1] == "ascii" || tokens[1] == "binary_little_endian" ||
               tokens[1] == "binary_big_endian");
    if (tokens[0] == "element" && tokens.size() == 3 && tokens[1] == "vertex") {
      if (ParseCount(tokens[2]) < 0) {
        throw InputError(path + ": PLY header: element vertex: expected a count, got '" +
                         tokens[2] + "'");
      }
      vertex = true;
    }
  }
  if (!format) {
    throw InputError(path +
                     ": PLY header: expected 'format ascii|binary_little_endian|"
                     "binary_big_endian 1.0'");
  }
  if (!vertex) throw InputError(path + ": PLY header: expected an 'element vertex <count>'");
}

// PCL runs in a child process stopped after this long, as LoadMesh's assimp (a reader that hangs
// on a corrupt file must not hang gf-refine).
constexpr double kReaderTimeoutSeconds = 300.0;

// PCL's part of LoadPclCloud; runs in a child process (PCL's readers crash on some corrupt files).
// Returns the points as bytes: a label flag, the count, x y z floats, then the labels.
std::string ReadPclPoints(const std::string& path, const std::string& extension) {
  pcl::PCLPointCloud2 blob;
  int status = -1;
  try {
    status =
        extension == "pcd" ? pcl::io::loadPCDFile(path, blob) : pcl::io::loadPLYFile(path, blob);
  } catch (const std::exception& e) {
    throw InputError(path + ": cannot read the " + extension + " point cloud: " + e.what());
  }
  if (status < 0) throw InputError(path + ": cannot read the " + extension + " point cloud");
  bool has_x = false, has_label = false;
  for (const pcl::PCLPointField& field : blob.fields) {
    has_x |= field.name == "x";
    has_label |= field.name == "label";
  }
  if (!has_x) throw InputError(path + ": field 'x': the cloud has no x/y/z coordinates");
  std::vector<float> xyz;
  std::vector<int32_t> labels;
  if (has_label) {
    pcl::PointCloud<pcl::PointXYZL> points;
    pcl::fromPCLPointCloud2(blob, points);
    for (const pcl::PointXYZL& p : points) {
      xyz.insert(xyz.end(), {p.x, p.y, p.z});
      labels.push_back(static_cast<int32_t>(p.label));
    }
  } else {
    pcl::PointCloud<pcl::PointXYZ> points;
    pcl::fromPCLPointCloud2(blob, points);
    for (const pcl::PointXYZ& p : points) xyz.insert(xyz.end(), {p.x, p.y, p.z});
  }
  const uint64_t count = xyz.size() / 3;
  std::string out(1, has_label ? 'L' : 'P');
  out.append(reinterpret_cast<const char*>(&count), sizeof(count));
  out.append(reinterpret_cast<const char*>(xyz.data()), xyz.size() * sizeof(float));
  out.append(reinterpret_cast<const char*>(labels.data()), labels.size() * sizeof(int32_t));
  return out;
}

ObjectCloud LoadPclCloud(const std::string& path,
                         const std::string& extension,
                         const std::vector<std::string>& part_names) {
  const std::string bytes = ReadFileToString(path);
  extension == "pcd" ? CheckPcdHeader(path, bytes) : CheckPlyHeader(path, bytes);
  const std::string read = RunInChildProcess(
      [&] { return ReadPclPoints(path, extension); }, kReaderTimeoutSeconds, path);
  uint64_t count = 0;
  const bool has_label = !read.empty() && read[0] == 'L';
  if (read.size() >= 1 + sizeof(count)) std::memcpy(&count, read.data() + 1, sizeof(count));
  const size_t expected = 1 + sizeof(count) + count * (12 + (has_label ? 4 : 0));
  if (read.size() != expected) throw InputError(path + ": the cloud reader returned a bad result");
  ObjectCloud cloud;
  cloud.source = path;
  cloud.object_id = Stem(path);
  const char* data = read.data() + 1 + sizeof(count);
  cloud.points.resize(count);
  for (uint64_t i = 0; i < count; ++i) std::memcpy(cloud.points[i].data(), data + 12 * i, 12);
  if (has_label) {
    cloud.labels.resize(count);
    std::memcpy(cloud.labels.data(), data + 12 * count, 4 * count);
    cloud.part_names = part_names;
    for (int32_t& label : cloud.labels) {
      if (label < -1 || label >= static_cast<int32_t>(part_names.size()))
        label = -1;  // a label without a name
    }
  }
  return cloud;
}

std::vector<Eigen::Matrix4d> ReadCsvGrasps(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path + ": cannot open the grasp file");
  std::vector<Eigen::Matrix4d> grasps;
  std::string line;
  int line_number = 0;
  std::vector<int> columns;  // of T00..T33 when a header names them (gf-refine's own CSV)
  while (std::getline(in, line)) {
    ++line_number;
    if (line.empty() || line[0] == '#') continue;
    for (char& c : line) {
      if (c == ',' || c == ';' || c == '\t') c = ' ';
    }
    std::istringstream fields(line);
    std::vector<double> values;
    std::string token;
    bool numeric = true;
    while (fields >> token) {
      char* end = nullptr;
      const double value = std::strtod(token.c_str(), &end);
      if (end == token.c_str() || *end != '\0') numeric = false;
      values.push_back(value);
    }
    if (values.empty()) continue;
    const std::string where = path + ": line " + std::to_string(line_number);
    if (!numeric) {
      if (grasps.empty() && line_number == 1) {  // a header line
        std::istringstream names(line);
        std::vector<std::string> header;
        for (std::string name; names >> name;) header.push_back(name);
        for (int k = 0; k < 16; ++k) {
          const std::string want = "T" + std::to_string(k / 4) + std::to_string(k % 4);
          const auto it = std::find(header.begin(), header.end(), want);
          if (it != header.end()) columns.push_back(static_cast<int>(it - header.begin()));
        }
        if (columns.size() != 16) columns.clear();
        continue;
      }
      throw InputError(where + ": expected 16 numbers (a row-major 4x4 pose)");
    }
    if (!columns.empty()) {
      std::vector<double> picked;
      for (int column : columns) {
        if (column >= static_cast<int>(values.size())) {
          throw InputError(where + ": expected a value in column " + std::to_string(column + 1));
        }
        picked.push_back(values[column]);
      }
      values = picked;
    }
    if (values.size() != 16) {
      throw InputError(where + ": expected 16 numbers (a row-major 4x4 pose), got " +
                       std::to_string(values.size()));
    }
    Eigen::Matrix4d T;
    for (int k = 0; k < 16; ++k) T(k / 4, k % 4) = values[k];
    CheckRigidPose(T, where);
    grasps.push_back(T);
  }
  return grasps;
}

std::vector<Eigen::Matrix4d> ReadJsonGrasps(const std::string& path) {
  const nlohmann::json json = ReadJsonFile(path);
  const nlohmann::json* list = &json;
  std::string key;
  if (json.is_object()) {
    for (const char* name : {"grasps", "transforms"}) {
      if (json.contains(name)) {
        list = &json.at(name);
        key = name;
      }
    }
    if (key.empty())
      throw InputError(path + ": expected an array of 4x4 poses or {\"grasps\": [...]}");
  }
  if (!list->is_array())
    throw InputError(path + ": field '" + key + "': expected an array of 4x4 poses");
  std::vector<Eigen::Matrix4d> grasps;
  for (size_t i = 0; i < list->size(); ++i) {
    const std::string where =
        path + ": field '" + (key.empty() ? "" : key) + "[" + std::to_string(i) + "]'";
    Eigen::Matrix4d T;
    if (!Matrix4FromJson((*list)[i], &T)) {
      // A null in the JSON is how NaN usually arrives.
      throw InputError(where + ": expected a 4x4 array of finite numbers");
    }
    CheckRigidPose(T, where);
    grasps.push_back(T);
  }
  return grasps;
}

}  // namespace

void RemoveNonFinitePoints(ObjectCloud* cloud) {
  size_t kept = 0;
  for (size_t i = 0; i < cloud->points.size(); ++i) {
    if (!cloud->points[i].allFinite()) continue;
    cloud->points[kept] = cloud->points[i];
    if (!cloud->labels.empty()) cloud->labels[kept] = cloud->labels[i];
    ++kept;
  }
  cloud->removed_non_finite += static_cast<int64_t>(cloud->points.size() - kept);
  cloud->points.resize(kept);
  if (!cloud->labels.empty()) cloud->labels.resize(kept);
  if (kept == 0 && cloud->removed_non_finite > 0) {
    throw InputError(cloud->source + ": all " + std::to_string(cloud->removed_non_finite) +
                     " points are NaN or inf (invalid depth pixels); no point is left");
  }
}

bool Matrix4FromJson(const nlohmann::json& m, Eigen::Matrix4d* T) {
  bool ok = m.is_array() && m.size() == 4;
  for (int r = 0; ok && r < 4; ++r) {
    ok = m[r].is_array() && m[r].size() == 4;
    for (int c = 0; ok && c < 4; ++c) {
      ok = m[r][c].is_number();
      if (ok) (*T)(r, c) = m[r][c].get<double>();
    }
  }
  return ok;
}

void CheckRigidPose(const Eigen::Matrix4d& T, const std::string& where) {
  if (!T.allFinite()) throw InputError(where + ": expected a finite 4x4 pose, got NaN or inf");
  if (!IsRigidTransform(T, 1e-4)) {
    throw InputError(where +
                     ": expected a rigid transform (orthonormal rotation, last row 0 0 0 1)");
  }
}

bool ObjectCloud::HasLabels() const {
  for (int32_t label : labels) {
    if (label >= 0) return true;
  }
  return false;
}

void CheckCloud(const ObjectCloud& cloud) {
  if (cloud.points.empty()) throw InputError(cloud.source + ": the point cloud is empty");
  for (size_t i = 0; i < cloud.points.size(); ++i) {
    if (!cloud.points[i].allFinite()) {
      throw InputError(cloud.source + ": point " + std::to_string(i) +
                       " is not finite (NaN or inf); remove invalid depth pixels first");
    }
  }
  if (!cloud.labels.empty() && cloud.labels.size() != cloud.points.size()) {
    throw InputError(cloud.source + ": expected one part label per point");
  }
}

ObjectCloud LoadObjectCloud(const std::string& path,
                            int cloud_index,
                            const std::vector<std::string>& part_names) {
  if (!FileExists(path)) throw InputError(path + ": no such file");
  const std::string extension = LowerExtension(path);
  ObjectCloud cloud;
  if (extension == "h5" || extension == "hdf5") {
    const ObservationSet set = ReadObservationFile(path);
    if (cloud_index < 0 || cloud_index >= static_cast<int>(set.size())) {
      throw InputError(path + ": cloud " + std::to_string(cloud_index) +
                       " requested, the file has " + std::to_string(set.size()));
    }
    cloud.source = path;
    cloud.object_id = set.object_id.empty() ? Stem(path) : set.object_id;
    cloud.points = set.clouds[cloud_index].points_obj;
    cloud.labels = set.clouds[cloud_index].part_labels;
    cloud.part_names = set.part_names;
    cloud.T_obj_camera = set.clouds[cloud_index].T_obj_camera;
  } else if (extension == "pcd" || extension == "ply") {
    cloud = LoadPclCloud(path, extension, part_names);
    RemoveNonFinitePoints(&cloud);
  } else {
    throw InputError(path + ": unknown cloud format '" + extension +
                     "' (expected .h5 observations, .pcd or .ply)");
  }
  CheckCloud(cloud);
  return cloud;
}

std::vector<Eigen::Matrix4d> ReadInitialGrasps(const std::string& path) {
  if (!FileExists(path)) throw InputError(path + ": no such file");
  const std::string extension = LowerExtension(path);
  std::vector<Eigen::Matrix4d> grasps;
  if (extension == "h5" || extension == "hdf5") {
    grasps = ReadGraspFile(path).T_obj_grasp;
    for (size_t i = 0; i < grasps.size(); ++i) {
      CheckRigidPose(grasps[i], path + ": grasps/transforms[" + std::to_string(i) + "]");
    }
  } else if (extension == "csv" || extension == "txt") {
    grasps = ReadCsvGrasps(path);
  } else if (extension == "json") {
    grasps = ReadJsonGrasps(path);
  } else {
    throw InputError(path + ": unknown grasp format '" + extension +
                     "' (expected .h5 (ours or ACRONYM), .csv or .json)");
  }
  if (grasps.empty()) throw InputError(path + ": holds no grasps");
  return grasps;
}

void WritePcdWithLabels(const std::string& path,
                        const std::vector<Eigen::Vector3f>& points,
                        const std::vector<int32_t>& labels) {
  std::ostringstream out;
  out << "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS x y z label\n"
      << "SIZE 4 4 4 4\nTYPE F F F U\nCOUNT 1 1 1 1\nWIDTH " << points.size()
      << "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " << points.size() << "\nDATA ascii\n";
  out.precision(9);
  for (size_t i = 0; i < points.size(); ++i) {
    out << points[i].x() << ' ' << points[i].y() << ' ' << points[i].z() << ' '
        << (i < labels.size() && labels[i] >= 0 ? labels[i] : 0) << '\n';
  }
  WriteFileAtomically(path, out.str());
}

}  // namespace gf
