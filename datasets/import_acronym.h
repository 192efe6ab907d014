// gf-datasets import-acronym: a user's ACRONYM data (one HDF5 grasp file per object, meshes from
// ShapeNetSem) into this project's layout, so that gf-datasets render and gf-train run on it.
//
// ACRONYM names its files <Category>_<ShapeNet id>_<scale>.h5; each holds `object/file` (the mesh
// path, relative to the mesh root), `object/scale` (the factor that takes the mesh file to
// metres: the same mesh appears at several scales), `grasps/transforms` and the label
// `grasps/qualities/flex/object_in_gripper`. For every grasp file:
//   1. the mesh is found below `meshes_dir` (docs/datasets.md lists the paths tried),
//   2. imported at the file's own scale and repaired as `gf-datasets import` does (never moved:
//      the grasps are in the mesh file's frame),
//   3. written as <output>/objects/meshes/<id>.ply with its manifest record (mass and friction
//      from the grasp file), and
//   4. its grasps as <output>/grasps/<id>.h5: transforms, labels and ACRONYM's motion fields
//      kept, source "imported", candidate_index = the grasp's row in the ACRONYM file, and the
//      provenance (the ACRONYM file, its object/file and scale) in graspflow/options_json.
// A grasp file whose mesh is missing or cannot be repaired is listed with the reason in
// <output>/objects/import_acronym_report.json and skipped; the others are imported.
#pragma once

#include "datasets/object_set.h"

#include <string>

namespace gf {

class OptionRegistry;

struct ImportAcronymOptions {
  std::string grasps_dir;              // ACRONYM grasp files (*.h5), searched recursively
  std::string meshes_dir;              // the mesh root that each file's object/file is relative to
  std::string output_dir = "acronym";  // objects/ (manifest.json, meshes/) and grasps/
  // Category of every object; empty: the file name's first '_'-separated word, lower-cased
  // ("Mug_1a2b…_0.01.h5" → "mug").
  std::string category;
  int threads = 0;  // 0: all cores
  // How meshes are checked and repaired (input, output, units, scale, target_size, recenter and
  // category of it are not used: the scale is each file's own, and nothing is moved).
  ImportObjectsOptions mesh;
  void Check() const;
  void Register(OptionRegistry* registry);
};

struct AcronymImportSummary {
  ObjectSetSummary objects;  // written ids, failures (grasp file, reason), the manifest
  std::string grasps_dir;    // <output>/grasps
  int64_t grasps = 0;        // grasps written, over all objects
  int64_t positives = 0;     // of them, labelled object_in_gripper = 1
};

AcronymImportSummary RunImportAcronym(const ImportAcronymOptions& options);

}  // namespace gf
