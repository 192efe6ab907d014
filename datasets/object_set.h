// Building object sets: the procedural default set and imports of a user's mesh folder.
//
// Both write the same layout (docs/formats.md):
//   <output>/manifest.json          the object list every later stage reads
//   <output>/meshes/<id>.ply        watertight, labelled meshes in metres
//   <output>/<command>_options.json the options the run used
//   <output>/<command>_report.json  what was written and what failed, with reasons
#pragma once

#include "core/mesh_io.h"
#include "core/mesh_repair.h"
#include "core/mesh_wrap.h"

#include <cstdint>
#include <string>
#include <vector>

namespace gf {

class OptionRegistry;

// Properties every object gets in the manifest.
struct ObjectDefaults {
  double mass = 0.2;           // kg (the datagen default of the paper's setup)
  double friction = 1.0;       // Coulomb coefficient, as ACRONYM's FleX runs
  double test_fraction = 0.2;  // share of objects per category held out for testing
  uint64_t split_seed = 0;     // keys the train/test split
  // "train" or "test" puts every object the run writes in that split (a curated test set); empty:
  // test_fraction of each category, drawn by split_seed, and rewritten objects keep theirs.
  std::string split;
  void Check() const;
  void Register(OptionRegistry* registry);
};

struct GenerateObjectsOptions {
  std::string output_dir = "objects";
  // Category names (the paper's 10 when empty): mug, hammer, bottle, box, cylinder, scissors,
  // spatula, fork, pan, bowl; and composite (random unions of primitives, not in the default).
  std::vector<std::string> categories;
  int objects_per_category = 3;
  uint64_t seed = 0;          // keys every object's shape: (seed, category, index)
  int angular_segments = 48;  // mesh resolution of round shapes
  // Write each category's part densities (CategoryPartDensities: a hammer's steel head and wooden
  // handle) to the manifest, so that the simulator puts the centre of mass where such an object
  // has it; false: every object of uniform density.
  bool part_densities = false;
  int threads = 0;  // 0: all cores
  ObjectDefaults defaults;
  void Check() const;
  void Register(OptionRegistry* registry);
};

struct ImportObjectsOptions {
  std::string input_dir;  // searched recursively for mesh files
  std::string output_dir = "objects";
  // Category of every imported object; empty: the name of the file's folder below input_dir
  // ("uncategorized" for files directly in it).
  std::string category;
  // Length unit of the files: m, cm, mm or in. Multiplied with `scale`.
  std::string units = "m";
  double scale = 1.0;
  // When > 0, rescale each object so its largest bounding-box side is this many metres (ShapeNet
  // meshes are normalised to unit size); applied after units and scale.
  double target_size = 0.0;
  // Move each object so its bounding box is centred in x, y and rests on z = 0 (the procedural
  // set's frame). Off by default: grasps are then expressed in the file's own frame.
  bool recenter = false;
  // Objects that are still open or non-manifold after repair are rejected (physics needs a volume).
  bool require_watertight = true;
  bool parts_from_submeshes =
      false;  // label faces by the sub-mesh (OBJ group, glTF node) they came from
  int threads = 0;
  MeshValidationOptions validation;
  // basic: merge, orient, stitch, fill holes (core/mesh_repair.h); wrap: alpha-wrap every mesh
  // (core/mesh_wrap.h); auto: basic, then the wrap for what basic leaves open.
  std::string repair_mode = "auto";
  MeshRepairOptions repair;
  MeshWrapOptions wrap;
  ObjectDefaults defaults;
  void Check() const;
  // The part of Check() on how each mesh is validated, repaired and described (validation, repair
  // mode, repair, wrap, defaults); gf-datasets import-acronym, which reads its meshes through these
  // options but has no input folder of its own, checks only this.
  void CheckMeshHandling() const;
  void Register(OptionRegistry* registry);
};

struct ObjectSetSummary {
  std::vector<std::string> written;  // object ids
  // (source, reason) for every item that failed; the others were written.
  std::vector<std::pair<std::string, std::string>> failed;
  std::string manifest_path;
};

// What importing one mesh file did.
struct MeshImportReport {
  // The step that made it watertight: "none needed", "basic repair", "hole filling", "alpha wrap".
  std::string watertight_by;
  std::string summary;  // the repair's (and the wrap's) summary, for the log and import_report.json
  double scale = 1.0;   // file units to metres, target_size included
  int loaded_faces = 0;
  MeshRepairReport repair;  // empty under repair "wrap"
  bool wrapped = false;
  MeshWrapReport wrap;  // when wrapped
};

// One file as RunImportObjects imports it, without writing it: load, scale, validate, repair (and
// wrap, as options.repair_mode says), recentre, check the volume. Throws InputError naming the
// file and the reason when it cannot become a watertight solid.
TriangleMesh ImportMesh(const std::string& path,
                        const ImportObjectsOptions& options,
                        MeshImportReport* report);

// Generates the procedural objects and writes (or updates) the manifest. Same options → identical
// files.
ObjectSetSummary RunGenerateObjects(const GenerateObjectsOptions& options);
// Imports every mesh file under input_dir: load, validate, repair, measure, write. A bad file is
// reported with its reason and skipped; the others are imported.
ObjectSetSummary RunImportObjects(const ImportObjectsOptions& options);

}  // namespace gf
