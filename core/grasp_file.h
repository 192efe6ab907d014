// Per-object grasp files (grasps/<object>.h5): the ACRONYM HDF5 layout plus GraspFlow's own fields.
//
// ACRONYM's python tools (acronym_tools.load_grasps / load_mesh) read our files, and ReadGraspFile
// reads ACRONYM's. Our additions live in groups ACRONYM does not have (grasps/graspflow/,
// graspflow/), so their tools never see them. docs/formats.md lists every dataset with dtype, shape
// and units.
//
// Kept free of HDF5 headers on purpose: only grasp_file.cc talks to the HDF5 library.
#pragma once

#include <Eigen/Core>

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace gf {

// Why a grasp got its label. Stored as uint8 in grasps/graspflow/reason.
enum class GraspReason : uint8_t {
  kHeld = 0,              // object still between both fingers after shaking: object_in_gripper = 1
  kCollision = 1,         // the open gripper intersects the object at the grasp pose
  kEmpty = 2,             // the fingers closed on nothing
  kLostWhileClosing = 3,  // the object was pushed out while the fingers closed
  kLostWhileShaking = 4,  // the object slipped out during the shake test
  kNotSimulated = 5,      // no trial was run (e.g. a candidate kept only for provenance)
};
constexpr int kNumGraspReasons = 6;
// "held", "collision", "empty", "lost_closing", "lost_shaking", "not_simulated"; "unknown"
// otherwise.
const char* ToString(GraspReason reason);

// How a grasp candidate was produced. Stored as uint8 in grasps/graspflow/source.
enum class GraspSource : uint8_t {
  kAntipodal = 0,    // antipodal surface sampler
  kRandom = 1,       // uniformly random pose near the surface
  kFarNegative = 2,  // deliberately far from the object (easy negative)
  kPerturbed = 3,    // a perturbation of another grasp (mining / augmentation)
  kImported = 4,     // read from another dataset (e.g. ACRONYM)
  kOnPolicy = 5,     // a base sampler's or the flow's grasp, labelled by gf-evaluate's judge
};
constexpr int kNumGraspSources = 6;
// "antipodal", "random", "far_negative", "perturbed", "imported", "on_policy"; "unknown" otherwise.
const char* ToString(GraspSource source);

// The object the grasps belong to: ACRONYM's object/ group. Physical values are those of the
// scaled mesh, in SI units.
struct GraspObjectInfo {
  std::string file;       // object/file: mesh path, relative to the mesh root (as ACRONYM's)
  double scale = 1.0;     // object/scale: factor applied to the mesh file's coordinates (> 0)
  double density = 0.0;   // object/density: kg/m³
  double mass = 0.0;      // object/mass: kg
  double friction = 1.0;  // object/friction: Coulomb coefficient
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();  // object/inertia: kg·m², about the COM
  Eigen::Vector3d com = Eigen::Vector3d::Zero();      // object/com: m, in the scaled mesh frame
  double volume = 0.0;                                // object/volume: m³

  bool operator==(const GraspObjectInfo& other) const;
  bool operator!=(const GraspObjectInfo& other) const { return !(*this == other); }
};

struct ObjectRecord;    // core/manifest.h
struct MassProperties;  // core/mesh.h
// The object/ group of a stored object: its manifest record (mesh path, mass, friction) and the
// mass properties of its mesh (already in metres: scale 1); density = mass / volume.
GraspObjectInfo ObjectInfoFor(const ObjectRecord& record, const MassProperties& props);

// All grasps of one object. Per-grasp arrays are parallel: entry i of each belongs to
// T_obj_grasp[i]. Optional per-grasp arrays are either empty (not recorded) or have size() entries.
struct GraspSet {
  GraspObjectInfo object;
  std::string gripper_type = "panda";         // gripper/type
  std::vector<double> gripper_configuration;  // gripper/configuration; gf-datagen: {max opening}, m

  // grasps/transforms, N×4×4 float64: the gripper base frame in the object (scaled mesh) frame, m.
  // Defines size(); the bottom row of each must be (0, 0, 0, 1).
  std::vector<Eigen::Matrix4d> T_obj_grasp;

  // grasps/qualities/flex/object_in_gripper: the success label, 0 or 1. Required: one per grasp
  // (grasps that were never simulated get 0 and reason kNotSimulated). int64 in the file.
  std::vector<int> object_in_gripper;
  // grasps/qualities/flex/object_motion_during_{closing,shaking}_{linear,angular}: how far the
  // object moved relative to the gripper in that phase (integrated speed), m for linear, rad for
  // angular. Optional.
  std::vector<double> closing_linear;
  std::vector<double> closing_angular;
  std::vector<double> shaking_linear;
  std::vector<double> shaking_angular;

  // GraspFlow's per-grasp fields, grasps/graspflow/…; each optional.
  std::vector<uint8_t> reason;         // GraspReason values
  std::vector<uint8_t> source;         // GraspSource values
  std::vector<double> final_width;     // m, between the pads' inner faces at the end of the trial
  std::vector<int32_t> contact_count;  // pad–object contact points at the end of the trial
  // Index of the grasp in the object's candidate stream, so merged and filtered sets can be traced
  // back to (seed, object, index) and deduplicated.
  std::vector<int64_t> candidate_index;
  // grasps/graspflow/hold_fraction, float64: the share of a grasp's K vote trials that held
  // (gf-datagen --votes K > 1; 0 for grasps never simulated), whose majority object_in_gripper is
  // (label 1 iff the fraction > 0.5). Kept out of object_in_gripper, which ACRONYM's readers take
  // as a 0/1 success, so that a fraction never reads as a success there.
  std::vector<double> hold_fraction;
  // Provenance of mined grasps (gf-augment), grasps/graspflow/…; each optional.
  // Index of the grasp this one perturbs, in the grasp file of the same object that was mined.
  std::vector<int64_t> parent_index;
  // What the perturbation was mined for: 0 = positive mining, 1 = hard-negative mining.
  std::vector<uint8_t> mining;
  // The perturbation, in the parent grasp's frame: (dx, dy, dz) m, then (roll, pitch, yaw) rad
  // (rpy = Rz·Ry·Rx, core/transform.h). T_obj_grasp = T_obj_parent · T(perturbation).
  std::vector<std::array<double, 6>> perturbation;

  // Run metadata, graspflow/…; all empty/zero in files from other tools.
  std::string options_json;  // the effective options of the run that wrote the file (JSON text)
  uint64_t seed = 0;         // the run's master seed
  std::string producer;      // program and version, e.g. "gf-datagen 0.1.0"

  size_t size() const { return T_obj_grasp.size(); }
  bool empty() const { return T_obj_grasp.empty(); }

  // Throws std::invalid_argument naming the field unless every per-grasp array has size() entries
  // (or is empty where optional), numbers are finite, labels are 0/1, reason/source values are
  // known enumerators, transforms end in (0, 0, 0, 1) and strings hold no NUL byte — everything
  // ReadGraspFile would reject, so a written file always reads back.
  void Check() const;

  // Appends other's grasps. Object and gripper info must be equal, and an optional array must be
  // recorded in both sets or in neither (a set with no grasps does not count). When *this has no
  // grasps it takes other's object, gripper and run metadata, so a default GraspSet can collect
  // parts; otherwise its own run metadata is kept. Throws std::invalid_argument naming the field;
  // *this is unchanged then.
  void Append(const GraspSet& other);
};

// Writes `set` to `path` atomically (a temporary in the same folder, renamed when complete; parent
// folders are created; an existing file is replaced). The same set always gives the same bytes.
// Throws std::invalid_argument if set.Check() fails, std::runtime_error naming the file on I/O
// errors.
void WriteGraspFile(const std::string& path, const GraspSet& set);

// Datasets a later stage stores in the same file beside a set (refine's scores under
// graspflow/refine/), so that no stage but core writes HDF5. Names are paths in the file; `groups`
// lists the new groups to create first, parents before children. Written after the set's own
// datasets, float64 and int64 little-endian, strings as variable-length UTF-8.
struct ExtraDatasets {
  struct Doubles {
    std::string name;
    std::vector<size_t> shape;  // row-major; the product of the extents is values.size()
    std::vector<double> values;
  };
  struct Integers {
    std::string name;
    std::vector<int64_t> values;  // 1-D
  };
  std::vector<std::string> groups;
  std::vector<std::pair<std::string, std::string>> strings;  // (name, value)
  std::vector<Doubles> doubles;
  std::vector<Integers> integers;
};
// WriteGraspFile with `extras` in the same file. Throws std::invalid_argument when a shape does not
// match its values or a name is empty.
void WriteGraspFile(const std::string& path, const GraspSet& set, const ExtraDatasets& extras);

// Reads a file written by WriteGraspFile or an ACRONYM grasp file. Fields the file lacks (our
// fields, ACRONYM's motion datasets) come back empty. Throws InputError (core/errors.h) naming
// the file and the dataset on anything missing or malformed.
GraspSet ReadGraspFile(const std::string& path);

}  // namespace gf
