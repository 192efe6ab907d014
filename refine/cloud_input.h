// Inputs of gf-refine: the observed object cloud and initial grasps from files.
//
// Clouds: this project's observation files (observations/<id>.h5, core/observation_file.h: one of
// the fused clouds, in the object frame, with part labels and names), or PCD / PLY files from a
// camera (PCL's readers; a `label` field, if present, gives the part labels, whose names come from
// the caller). The cloud's frame is the "object" frame of everything downstream.
// Grasps: HDF5 grasp files (ours or ACRONYM's, core/grasp_file.h), CSV with 16 numbers per line (a
// row-major 4×4 T_obj_grasp; a header line and '#' comments are skipped) or JSON (an array of 4×4
// arrays, or {"grasps": [...]}, or {"transforms": [...]}).
#pragma once

#include <Eigen/Core>
#include <nlohmann/json_fwd.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace gf {

struct ObjectCloud {
  std::string source;     // the file it came from
  std::string object_id;  // from an observation file; the file stem otherwise
  std::vector<Eigen::Vector3f> points;
  std::vector<int32_t> labels;  // one per point (-1: unlabelled), or empty
  std::vector<std::string> part_names;
  // The cameras that saw the cloud (an observation file's views, or a scan's camera), in the
  // object frame; empty when unknown (a PCD/PLY object cloud).
  std::vector<Eigen::Matrix4d> T_obj_camera;
  int64_t removed_non_finite = 0;  // NaN / inf points dropped on reading (invalid depth pixels)
  bool HasLabels() const;
};

// Reads cloud `cloud_index` of an observation file, or a .pcd / .ply file. `part_names` names the
// label values of a PCD/PLY cloud (ignored for observation files, which carry their names). A
// PCD/PLY's NaN and inf points (a depth camera's invalid pixels) are removed and counted.
// Throws InputError naming the file: unreadable, not a PCD/PLY (the header and the data size are
// checked before PCL's reader sees the file), unknown extension, index out of range, or empty.
ObjectCloud LoadObjectCloud(const std::string& path,
                            int cloud_index,
                            const std::vector<std::string>& part_names = {});

// Drops the non-finite points (and their labels), adding their count to removed_non_finite.
// Throws InputError when no point is left of a cloud that had some.
void RemoveNonFinitePoints(ObjectCloud* cloud);

// Throws InputError("<source>: ...") for an empty cloud or a non-finite point (its index).
void CheckCloud(const ObjectCloud& cloud);

// A JSON 4×4 array of numbers (rows) into *T; false when it is not one (a null, how NaN usually
// arrives in JSON, included). Rigidity is not checked (CheckRigidPose).
bool Matrix4FromJson(const nlohmann::json& value, Eigen::Matrix4d* T);

// Throws InputError("<where>: ...") unless T is finite and rigid (orthonormal rotation, last row
// 0 0 0 1, to 1e-4).
void CheckRigidPose(const Eigen::Matrix4d& T, const std::string& where);

// Reads initial grasps T_obj_grasp. Throws InputError naming the file and the line / entry for a
// malformed, non-finite or non-rigid pose.
std::vector<Eigen::Matrix4d> ReadInitialGrasps(const std::string& path);

// Writes `points` as an ASCII PCD with a `label` field (tests and examples).
void WritePcdWithLabels(const std::string& path,
                        const std::vector<Eigen::Vector3f>& points,
                        const std::vector<int32_t>& labels);

}  // namespace gf
