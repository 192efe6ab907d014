#include "datasets/import_acronym.h"

#include "core/errors.h"
#include "core/file_utils.h"
#include "core/grasp_file.h"
#include "core/manifest.h"
#include "core/mesh.h"
#include "core/options.h"
#include "datasets/object_writer.h"

#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <filesystem>
#include <map>
#include <numeric>

namespace gf {
namespace fs = std::filesystem;
namespace {

struct AcronymItem {
  std::string path;      // the grasp file
  std::string relative;  // below grasps_dir
  std::string id;
  std::string category;
};

// *.h5 below grasps_dir, sorted, ids from the file names (made unique like the mesh importer's).
std::vector<AcronymItem> ListGraspFiles(const ImportAcronymOptions& options) {
  std::vector<AcronymItem> items;
  for (const auto& entry : fs::recursive_directory_iterator(options.grasps_dir)) {
    if (!entry.is_regular_file() || LowerExtension(entry.path().string()) != "h5") continue;
    AcronymItem item;
    item.path = entry.path().string();
    item.relative =
        entry.path().lexically_relative(fs::path(options.grasps_dir).lexically_normal()).string();
    const std::string stem = entry.path().stem().string();
    item.id = SanitizeObjectId(stem);
    const std::string first_word = stem.substr(0, stem.find('_'));
    item.category = !options.category.empty() ? options.category
                    : first_word == stem      ? "uncategorized"
                                              : SanitizeObjectId(first_word);
    items.push_back(item);
  }
  std::sort(items.begin(), items.end(), [](const AcronymItem& a, const AcronymItem& b) {
    return a.relative < b.relative;
  });
  std::map<std::string, int> uses;
  for (AcronymItem& item : items) {
    const int n = uses[item.id]++;
    if (n > 0) item.id += "_" + std::to_string(n);
  }
  return items;
}

// ACRONYM's object/file is relative to the mesh root ("meshes/Mug/<id>.obj"). Users keep that
// tree, or point at its meshes/ folder, or at a flat folder of the files: those three, in order.
std::string FindMesh(const std::string& meshes_dir,
                     const std::string& object_file,
                     const std::string& grasp_file) {
  if (object_file.empty()) {
    throw InputError(grasp_file + ": object/file: expected the mesh's path, got an empty string");
  }
  const fs::path file(object_file);
  std::vector<fs::path> tried = {fs::path(meshes_dir) / file};
  auto first = file.begin();
  if (first != file.end() && *first == "meshes") {
    fs::path rest;
    for (auto it = std::next(first); it != file.end(); ++it) rest /= *it;
    tried.push_back(fs::path(meshes_dir) / rest);
  }
  tried.push_back(fs::path(meshes_dir) / file.filename());
  std::string listed;
  for (const fs::path& path : tried) {
    if (fs::is_regular_file(path)) return path.string();
    listed += (listed.empty() ? "" : ", ") + path.string();
  }
  throw InputError(grasp_file + ": object/file '" + object_file +
                   "': no such mesh below --meshes (tried " + listed + ")");
}

// The grasps of one ACRONYM file in this project's layout, for the stored object.
GraspSet ConvertGrasps(GraspSet acronym,
                       const ObjectRecord& record,
                       const MassProperties& props,
                       const AcronymItem& item,
                       const std::string& mesh_path) {
  nlohmann::json provenance = {{"acronym_file", item.path},
                               {"object_file", acronym.object.file},
                               {"object_scale", acronym.object.scale},
                               {"mesh", mesh_path}};
  GraspSet out = std::move(acronym);
  out.object = ObjectInfoFor(record, props);
  const size_t n = out.size();
  out.source.assign(n, static_cast<uint8_t>(GraspSource::kImported));
  out.candidate_index.resize(n);
  std::iota(out.candidate_index.begin(), out.candidate_index.end(), int64_t{0});
  out.options_json = provenance.dump();
  out.producer = "gf-datasets import-acronym";
  return out;
}

}  // namespace

void ImportAcronymOptions::Check() const {
  CheckOption(!grasps_dir.empty() && fs::is_directory(grasps_dir),
              "grasps",
              "an existing folder of ACRONYM grasp files, got '" + grasps_dir + "'");
  CheckOption(!meshes_dir.empty() && fs::is_directory(meshes_dir),
              "meshes",
              "an existing folder (the mesh root of object/file), got '" + meshes_dir + "'");
  CheckOption(!output_dir.empty(), "output", "an output folder");
  CheckOption(category.empty() || IsValidObjectId(category), "category", "[a-z0-9_-]+ or empty");
  CheckOption(threads >= 0, "threads", "0 (all cores) or a positive count");
  mesh.CheckMeshHandling();
}

void ImportAcronymOptions::Register(OptionRegistry* r) {
  r->Add("grasps", &grasps_dir, "folder of ACRONYM grasp files (*.h5, searched recursively)");
  r->Add("meshes", &meshes_dir, "the mesh root that each file's object/file is relative to");
  r->Add("output", &output_dir, "output folder: objects/ (manifest, meshes) and grasps/");
  r->Add("category", &category, "category of every object (empty: the file name's first word)");
  r->Add("threads", &threads, "worker threads (0: all cores)");
  r->Add("require_watertight", &mesh.require_watertight, "reject meshes that stay open");
  r->Add("max_faces", &mesh.validation.max_faces, "reject meshes with more triangles than this");
  r->Add("repair",
         &mesh.repair_mode,
         "basic (merge, orient, stitch, fill holes) | wrap (alpha wrap) | auto (basic, then wrap)");
  // The object's mass and friction come from each file (ACRONYM's FleX values); the split options
  // are the object sets' own.
  r->Add("mass", &mesh.defaults.mass, "object mass for a file whose object/mass is 0, kg");
  r->Add("test_fraction", &mesh.defaults.test_fraction, "share of each category held out as test");
  r->Add("split_seed", &mesh.defaults.split_seed, "seed of the train/test split");
  r->Add("split",
         &mesh.defaults.split,
         "train | test: the split of every object written (empty: by test_fraction)");
}

AcronymImportSummary RunImportAcronym(const ImportAcronymOptions& options) {
  options.Check();
  const std::vector<AcronymItem> items = ListGraspFiles(options);
  const std::string objects_dir = options.output_dir + "/objects";
  AcronymImportSummary summary;
  summary.grasps_dir = options.output_dir + "/grasps";
  spdlog::info("import-acronym: {} grasp files under {}", items.size(), options.grasps_dir);
  std::vector<int64_t> grasps(items.size(), 0), positives(items.size(), 0);
  std::vector<std::string> repaired(items.size());
  ObjectResults results = BuildObjects(
      items.size(),
      options.threads,
      "import acronym",
      [&](size_t k) { return items[k].relative; },
      [&](size_t k) {
        const AcronymItem& item = items[k];
        GraspSet acronym = ReadGraspFile(item.path);
        const std::string mesh_path = FindMesh(options.meshes_dir, acronym.object.file, item.path);
        ImportObjectsOptions one = options.mesh;
        one.input_dir = options.meshes_dir;
        one.output_dir = objects_dir;
        one.units = "m";
        one.scale = acronym.object.scale;  // this file's own: one mesh comes at several scales
        one.target_size = 0.0;
        one.recenter = false;  // the grasps are in the mesh file's frame
        if (!(one.scale > 0.0)) {
          throw InputError(item.path + ": object/scale: expected a positive factor, got " +
                           std::to_string(one.scale));
        }
        ObjectDefaults defaults = options.mesh.defaults;
        if (acronym.object.mass > 0.0) defaults.mass = acronym.object.mass;
        defaults.friction = acronym.object.friction;
        MeshImportReport report;
        TriangleMesh mesh;
        try {
          mesh = ImportMesh(mesh_path, one, &report);
        } catch (const InputError& e) {
          throw InputError(item.path + ": its mesh: " + e.what());
        }
        const ObjectRecord record = WriteObject(mesh,
                                                item.id,
                                                item.category,
                                                "acronym:" + item.relative,
                                                one.scale,
                                                defaults,
                                                objects_dir);
        const GraspSet converted =
            ConvertGrasps(std::move(acronym), record, ComputeMassProperties(mesh), item, mesh_path);
        WriteGraspFile(summary.grasps_dir + "/" + item.id + ".h5", converted);
        grasps[k] = static_cast<int64_t>(converted.size());
        positives[k] =
            std::count(converted.object_in_gripper.begin(), converted.object_in_gripper.end(), 1);
        repaired[k] = report.watertight_by + ": " + report.summary;
        return record;
      });
  std::map<std::string, size_t> item_of_id;
  for (size_t k = 0; k < items.size(); ++k) item_of_id[items[k].id] = k;
  for (const ObjectRecord& r : results.written) {
    const size_t k = item_of_id.at(r.id);
    results.repaired.emplace_back(r.id, repaired[k]);
    summary.grasps += grasps[k];
    summary.positives += positives[k];
  }
  summary.objects = FinishObjectSet(
      objects_dir, "import_acronym", OptionsToJson(options), options.mesh.defaults, results);
  spdlog::info("import-acronym: {} grasps ({} positive) of {} objects in {}",
               summary.grasps,
               summary.positives,
               results.written.size(),
               summary.grasps_dir);
  return summary;
}

}  // namespace gf
