#include "core/grasp_file.h"

#include "core/errors.h"
#include "core/file_utils.h"
#include "core/hdf5_utils.h"
#include "core/manifest.h"
#include "core/mesh.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>

namespace gf {
namespace {

// Dataset paths. ACRONYM's, then ours: grasps/graspflow/ per grasp, graspflow/ per file.
constexpr const char* kTransforms = "grasps/transforms";
constexpr const char* kFlex = "grasps/qualities/flex/";
constexpr const char* kLabel = "grasps/qualities/flex/object_in_gripper";
constexpr const char* kOurGrasps = "grasps/graspflow/";
constexpr const char* kOurFile = "graspflow/";
constexpr int32_t kFormatVersion = 1;
constexpr const char* kOnePerGrasp = "one per grasp in grasps/transforms";

const char* const kMotions[4] = {"object_motion_during_closing_linear",
                                 "object_motion_during_closing_angular",
                                 "object_motion_during_shaking_linear",
                                 "object_motion_during_shaking_angular"};

// Chunked so that readers can take slices. Measured on 100k grasps (docs/formats.md): deflate
// saves only the constant bottom rows of the transforms and little on float arrays but makes
// writing 30x and reading 10x slower, so floats are stored raw; integer arrays (labels, reasons,
// indices) shrink to a few percent, so they get shuffle + deflate 1.
constexpr H5Chunking kTransformChunks{4096, 0};  // 512 KiB chunks
constexpr H5Chunking kFloatChunks{65536, 0};
constexpr H5Chunking kIntegerChunks{65536, 1};

bool HasUnitBottomRow(const Eigen::Matrix4d& T) {
  return (T.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() <= 1e-6;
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

// The motion field stored under kMotions[i]; const or not, as `set` is.
template <typename Set>
auto* Motion(Set* set, int i) {
  decltype(&set->closing_linear) fields[4] = {
      &set->closing_linear, &set->closing_angular, &set->shaking_linear, &set->shaking_angular};
  return fields[i];
}

void WriteAll(const GraspSet& set, H5Writer& w) {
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
  // ACRONYM stores its one value as a scalar; keep that shape for readers that expect it.
  const std::vector<double>& config = set.gripper_configuration;
  w.SmallDoubles("gripper/configuration",
                 config.data(),
                 config.size() == 1 ? std::vector<hsize_t>{} : std::vector<hsize_t>{config.size()});

  w.Group("grasps");
  w.Matrices(kTransforms, set.T_obj_grasp, kTransformChunks);
  w.Group("grasps/qualities");
  w.Group("grasps/qualities/flex");
  w.Array(kLabel, set.object_in_gripper, H5T_STD_I64LE, kIntegerChunks);
  for (int i = 0; i < 4; ++i) {
    const std::vector<double>& values = *Motion(&set, i);
    if (!values.empty()) {
      w.Array(kFlex + std::string(kMotions[i]), values, H5T_IEEE_F64LE, kFloatChunks);
    }
  }

  const std::string g = kOurGrasps;
  w.Group("grasps/graspflow");
  if (!set.reason.empty()) w.Array(g + "reason", set.reason, H5T_STD_U8LE, kIntegerChunks);
  if (!set.source.empty()) w.Array(g + "source", set.source, H5T_STD_U8LE, kIntegerChunks);
  if (!set.final_width.empty()) {
    w.Array(g + "final_width", set.final_width, H5T_IEEE_F64LE, kFloatChunks);
  }
  if (!set.contact_count.empty()) {
    w.Array(g + "contact_count", set.contact_count, H5T_STD_I32LE, kIntegerChunks);
  }
  if (!set.candidate_index.empty()) {
    w.Array(g + "candidate_index", set.candidate_index, H5T_STD_I64LE, kIntegerChunks);
  }
  if (!set.hold_fraction.empty()) {
    w.Array(g + "hold_fraction", set.hold_fraction, H5T_IEEE_F64LE, kFloatChunks);
  }
  if (!set.parent_index.empty()) {
    w.Array(g + "parent_index", set.parent_index, H5T_STD_I64LE, kIntegerChunks);
  }
  if (!set.mining.empty()) w.Array(g + "mining", set.mining, H5T_STD_U8LE, kIntegerChunks);
  if (!set.perturbation.empty()) {
    w.Array(g + "perturbation",
            set.perturbation.front().data(),
            {set.perturbation.size(), 6},
            H5T_IEEE_F64LE,
            kFloatChunks);
  }

  const std::string f = kOurFile;
  w.Group("graspflow");
  w.Scalar(f + "format_version", kFormatVersion);
  w.String(f + "producer", set.producer);
  w.Scalar(f + "seed", set.seed);
  w.String(f + "options_json", set.options_json);
}

void ReadEnum(
    const H5Reader& r, const std::string& name, size_t n, int count, std::vector<uint8_t>* out) {
  if (!r.Has(name)) return;
  *out = r.Array<uint8_t>(name, n, kOnePerGrasp);
  for (size_t i = 0; i < n; ++i) {
    if ((*out)[i] >= count) {
      r.Fail(name,
             "entry " + std::to_string(i) + " is " + std::to_string((*out)[i]) + ", expected 0.." +
                 std::to_string(count - 1));
    }
  }
}

template <typename T>
void ReadOptional(const H5Reader& r, const std::string& name, size_t n, std::vector<T>* out) {
  if (r.Has(name)) *out = r.Array<T>(name, n, kOnePerGrasp);
}

GraspSet ReadAll(const H5Reader& r) {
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
    r.Fail("object/inertia", "expected shape 3x3, found " + H5ShapeText(shape));
  }
  set.object.inertia =
      Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(inertia.data());
  const std::vector<double> com = r.Doubles("object/com", &shape);
  if (shape != std::vector<hsize_t>{3}) {
    r.Fail("object/com", "expected shape 3, found " + H5ShapeText(shape));
  }
  set.object.com = Eigen::Vector3d(com[0], com[1], com[2]);

  set.gripper_type = r.String("gripper/type");
  set.gripper_configuration = r.Doubles("gripper/configuration", &shape);
  if (shape.size() > 1) {
    r.Fail("gripper/configuration",
           "expected a scalar or a 1-D array, found " + H5ShapeText(shape));
  }

  set.T_obj_grasp = r.Matrices(kTransforms);
  const size_t n = set.size();
  for (size_t i = 0; i < n; ++i) {
    if (!HasUnitBottomRow(set.T_obj_grasp[i])) {
      r.Fail(kTransforms, "entry " + std::to_string(i) + ": bottom row is not (0, 0, 0, 1)");
    }
  }
  set.object_in_gripper = r.Array<int>(kLabel, n, kOnePerGrasp);
  for (size_t i = 0; i < n; ++i) {
    if (set.object_in_gripper[i] != 0 && set.object_in_gripper[i] != 1) {
      r.Fail(kLabel, "entry " + std::to_string(i) + " is not 0 or 1");
    }
  }
  for (int i = 0; i < 4; ++i) ReadOptional(r, kFlex + std::string(kMotions[i]), n, Motion(&set, i));

  const std::string g = kOurGrasps;
  ReadEnum(r, g + "reason", n, kNumGraspReasons, &set.reason);
  ReadEnum(r, g + "source", n, kNumGraspSources, &set.source);
  ReadOptional(r, g + "final_width", n, &set.final_width);
  ReadOptional(r, g + "contact_count", n, &set.contact_count);
  ReadOptional(r, g + "candidate_index", n, &set.candidate_index);
  ReadOptional(r, g + "hold_fraction", n, &set.hold_fraction);
  ReadOptional(r, g + "parent_index", n, &set.parent_index);
  ReadEnum(r, g + "mining", n, 2, &set.mining);
  if (r.Has(g + "perturbation")) {
    const std::vector<double> values = r.Doubles(g + "perturbation", &shape);
    if (shape != std::vector<hsize_t>{n, 6}) {
      r.Fail(g + "perturbation",
             "expected shape " + H5ShapeText({n, 6}) + " (one per grasp), found " +
                 H5ShapeText(shape));
    }
    set.perturbation.resize(n);
    for (size_t i = 0; i < n; ++i) {
      std::copy(values.begin() + 6 * i, values.begin() + 6 * i + 6, set.perturbation[i].begin());
    }
  }

  if (r.Has("graspflow")) {
    const std::string f = kOurFile;
    const std::vector<int64_t> version = r.Integers(f + "format_version", &shape);
    if (version.size() != 1 || version[0] != kFormatVersion) {
      r.Fail(
          f + "format_version",
          "expected " + std::to_string(kFormatVersion) + " (a newer GraspFlow wrote this file?)");
    }
    set.producer = r.String(f + "producer");
    set.options_json = r.String(f + "options_json");
    const H5Dataset seed = r.Open(f + "seed");
    if (seed.type_class != H5T_INTEGER || seed.count != 1 || !seed.shape.empty()) {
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
    case GraspSource::kOnPolicy:
      return "on_policy";
  }
  return "unknown";
}

GraspObjectInfo ObjectInfoFor(const ObjectRecord& record, const MassProperties& props) {
  GraspObjectInfo info;
  info.file = record.mesh;
  info.scale = 1.0;  // the stored mesh is already in metres
  info.mass = record.mass;
  info.friction = record.friction;
  info.volume = props.volume;
  info.density = props.volume > 0 ? record.mass / props.volume : 0.0;
  info.com = props.centroid;
  info.inertia = props.inertia_unit_density * info.density;
  return info;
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
  check_size("hold_fraction", hold_fraction.size(), true);
  for (size_t i = 0; i < hold_fraction.size(); ++i) {
    const double f = hold_fraction[i];
    if (!(f >= 0.0 && f <= 1.0)) {
      fail("hold_fraction", "entry " + std::to_string(i) + " is not a fraction in [0, 1]");
    }
    if ((f > 0.5) != (object_in_gripper[i] == 1)) {
      fail("hold_fraction",
           "entry " + std::to_string(i) + " (" + std::to_string(f) +
               ") disagrees with object_in_gripper (label 1 iff the fraction > 0.5)");
    }
  }
  check_size("parent_index", parent_index.size(), true);
  check_size("mining", mining.size(), true);
  check_size("perturbation", perturbation.size(), true);
  for (size_t i = 0; i < mining.size(); ++i) {
    if (mining[i] > 1) fail("mining", "entry " + std::to_string(i) + " is not 0 or 1");
  }
  for (size_t i = 0; i < perturbation.size(); ++i) {
    for (double v : perturbation[i]) {
      if (!std::isfinite(v)) fail("perturbation", "entry " + std::to_string(i) + " is not finite");
    }
  }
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
    action("hold_fraction", hold_fraction, other.hold_fraction);
    action("parent_index", parent_index, other.parent_index);
    action("mining", mining, other.mining);
    action("perturbation", perturbation, other.perturbation);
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
  WriteH5FileAtomically(path, set, WriteAll);
}

void WriteGraspFile(const std::string& path, const GraspSet& set, const ExtraDatasets& extras) {
  for (const ExtraDatasets::Doubles& d : extras.doubles) {
    size_t count = 1;
    for (size_t extent : d.shape) count *= extent;
    if (d.name.empty() || count != d.values.size()) {
      throw std::invalid_argument(path + ": extra dataset '" + d.name +
                                  "': " + std::to_string(d.values.size()) +
                                  " values do not fill its shape");
    }
  }
  for (const auto& [name, value] : extras.strings) {
    if (name.empty() || value.find('\0') != std::string::npos) {
      throw std::invalid_argument(path + ": extra string '" + name + "': empty name or NUL byte");
    }
  }
  WriteH5FileAtomically(path, set, [&](const GraspSet& s, H5Writer& w) {
    WriteAll(s, w);
    for (const std::string& group : extras.groups) w.Group(group);
    for (const auto& [name, value] : extras.strings) w.String(name, value);
    for (const ExtraDatasets::Doubles& d : extras.doubles) {
      const std::vector<hsize_t> shape(d.shape.begin(), d.shape.end());
      w.Array(d.name, d.values.data(), shape, H5T_IEEE_F64LE, kFloatChunks);
    }
    for (const ExtraDatasets::Integers& d : extras.integers) {
      w.Array(d.name, d.values, H5T_STD_I64LE, kIntegerChunks);
    }
  });
}

GraspSet ReadGraspFile(const std::string& path) { return ReadH5FileChecked(path, ReadAll); }

}  // namespace gf
