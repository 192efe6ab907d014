// RunImportObjects: a folder of user meshes (ShapeNet, YCB, scans, CAD exports) into an object set.
#include "core/errors.h"
#include "core/file_utils.h"
#include "core/mesh_io.h"
#include "core/mesh_repair.h"
#include "core/options.h"
#include "datasets/object_set.h"
#include "datasets/object_writer.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <optional>

namespace gf {
namespace fs = std::filesystem;
namespace {

double UnitFactor(const std::string& units) {
  if (units == "m") return 1.0;
  if (units == "cm") return 0.01;
  if (units == "mm") return 0.001;
  if (units == "in") return 0.0254;
  throw OptionError("option 'units': expected m, cm, mm or in, got '" + units + "'");
}

struct ImportItem {
  std::string path;
  std::string relative;
  std::string id;
  std::string category;
};

// Mesh files below `root`, sorted, with unique ids (the relative path without extension, sanitised;
// the extension is appended where two files would share an id).
std::vector<ImportItem> ListMeshFiles(const ImportObjectsOptions& options, size_t* skipped) {
  std::vector<ImportItem> items;
  for (const auto& entry : fs::recursive_directory_iterator(options.input_dir)) {
    if (!entry.is_regular_file()) continue;
    const std::string path = entry.path().string();
    if (!IsMeshFileExtension(path)) {
      ++*skipped;
      continue;
    }
    ImportItem item;
    item.path = path;
    // Lexical, not fs::relative: a symlinked file keeps the name of its link (fs::relative would
    // resolve it to its target's path).
    const fs::path relative =
        entry.path().lexically_relative(fs::path(options.input_dir).lexically_normal());
    item.relative = relative.string();
    item.id = SanitizeObjectId((relative.parent_path() / relative.stem()).string());
    const std::string folder = relative.parent_path().filename().string();
    item.category = !options.category.empty() ? options.category
                    : folder.empty()          ? "uncategorized"
                                              : SanitizeObjectId(folder);
    items.push_back(item);
  }
  std::sort(items.begin(), items.end(), [](const ImportItem& a, const ImportItem& b) {
    return a.relative < b.relative;
  });
  std::map<std::string, int> uses;
  for (const ImportItem& item : items) ++uses[item.id];
  for (ImportItem& item : items) {
    if (uses[item.id] > 1) item.id += "_" + LowerExtension(item.path);
  }
  return items;
}

// Imports and writes one file; *report says what made it watertight.
ObjectRecord ImportOne(const ImportItem& item,
                       const ImportObjectsOptions& options,
                       MeshImportReport* report) {
  const TriangleMesh mesh = ImportMesh(item.path, options, report);
  return WriteObject(mesh,
                     item.id,
                     item.category,
                     "import:" + item.relative,
                     report->scale,
                     options.defaults,
                     options.output_dir);
}

}  // namespace

TriangleMesh ImportMesh(const std::string& path,
                        const ImportObjectsOptions& options,
                        MeshImportReport* report) {
  *report = MeshImportReport();
  MeshLoadOptions load;
  load.scale = options.scale * UnitFactor(options.units);
  load.parts_from_submeshes = options.parts_from_submeshes;
  TriangleMesh mesh = LoadMesh(path, load);
  report->loaded_faces = static_cast<int>(mesh.faces.size());
  report->scale = load.scale;
  if (options.target_size > 0.0) {
    const double extent = ComputeMassProperties(mesh).Extent().maxCoeff();
    if (!(extent > 0.0)) throw InputError(path + ": extent: the mesh has zero size");
    const double factor = options.target_size / extent;
    for (Eigen::Vector3d& v : mesh.vertices) v *= factor;
    report->scale *= factor;
  }
  ValidateMesh(mesh, path, options.validation);
  MeshRepairReport& repair = report->repair;
  std::string& how = report->summary;
  // The wrap wraps the input, not basic's patches: keep it while a wrap may follow.
  const std::optional<TriangleMesh> loaded =
      options.repair_mode == "basic" ? std::nullopt : std::optional<TriangleMesh>(mesh);
  if (options.repair_mode != "wrap") {
    mesh = RepairMesh(mesh, options.repair, &repair);
    how = repair.Summary();
  }
  // Closed by its edges but crossing itself (overlapping shells): physics needs one surface.
  const bool wrap_it = options.repair_mode == "wrap" ||
                       (options.repair_mode == "auto" &&
                        (!repair.topology.IsWatertight() || repair.self_intersecting));
  report->watertight_by = repair.holes_filled > 0 ? "hole filling"
                          : repair.stitched_boundary_edges > 0 || repair.merged_vertices > 0 ||
                                  repair.reversed_orientation
                              ? "basic repair"
                              : "none needed";
  if (wrap_it) {
    report->wrapped = true;
    TriangleMesh wrapped = WrapMesh(*loaded, options.wrap, &report->wrap);
    how = (how.empty() ? "" : how + "; then ") + report->wrap.Summary();
    if (!report->wrap.accepted) {
      throw InputError(path + ": repair: the alpha wrap deviates " +
                       std::to_string(report->wrap.deviation * 1e3) +
                       " mm from the input, more than --max_wrap_deviation allows (" + how + ")");
    }
    mesh = std::move(wrapped);
    repair.topology = ComputeTopology(mesh);
    report->watertight_by = "alpha wrap";
  }
  if (options.require_watertight && !repair.topology.IsWatertight()) {
    throw InputError(path + ": topology: not watertight after repair (" + how +
                     "); try --repair auto or wrap, or pass --require_watertight=false");
  }
  if (options.recenter) {
    const MassProperties props = ComputeMassProperties(mesh);
    const Eigen::Vector3d shift(-0.5 * (props.bbox_min.x() + props.bbox_max.x()),
                                -0.5 * (props.bbox_min.y() + props.bbox_max.y()),
                                -props.bbox_min.z());
    for (Eigen::Vector3d& v : mesh.vertices) v += shift;
  }
  if (repair.topology.IsWatertight()) {
    // A closed surface of zero thickness (a flat sheet whose border hole filling closed on both
    // sides) encloses a volume of rounding noise; real objects enclose > 1e-6 of the cube on their
    // largest side.
    const MassProperties props = ComputeMassProperties(mesh);
    const double box = std::pow(props.Extent().maxCoeff(), 3);
    if (!(props.volume > 1e-6 * box)) {
      throw InputError(path + ": volume: expected a positive volume after repair, got " +
                       std::to_string(props.volume) + " m³ for an object of " +
                       std::to_string(props.Extent().maxCoeff()) +
                       " m (a flat or inside-out surface)");
    }
  }
  return mesh;
}

void ImportObjectsOptions::Check() const {
  CheckOption(!input_dir.empty(), "input", "a folder of mesh files");
  CheckOption(fs::is_directory(input_dir), "input", "an existing folder, got '" + input_dir + "'");
  CheckOption(!output_dir.empty(), "output", "an output folder");
  CheckOption(category.empty() || IsValidObjectId(category), "category", "[a-z0-9_-]+ or empty");
  UnitFactor(units);
  CheckOption(scale > 0.0, "scale", "a positive factor");
  CheckOption(target_size >= 0.0, "target_size", "0 (keep size) or a positive length in metres");
  CheckOption(threads >= 0, "threads", "0 (all cores) or a positive count");
  CheckMeshHandling();
}

void ImportObjectsOptions::CheckMeshHandling() const {
  validation.Check();
  CheckOption(repair_mode == "basic" || repair_mode == "wrap" || repair_mode == "auto",
              "repair",
              "basic, wrap or auto");
  repair.Check();
  wrap.Check();
  defaults.Check();
}

void ImportObjectsOptions::Register(OptionRegistry* r) {
  r->Add("input", &input_dir, "folder searched recursively for mesh files (any assimp format)");
  r->Add("output", &output_dir, "folder of the object set (manifest.json, meshes/)");
  r->Add("category", &category, "category of every object (empty: the file's folder name)");
  r->Add("units", &units, "length unit of the files: m, cm, mm or in");
  r->Add("scale", &scale, "extra factor applied to the coordinates");
  r->Add("target_size", &target_size, "if > 0, rescale so the largest side is this many metres");
  r->Add("recenter", &recenter, "centre each object in x, y and rest it on z = 0");
  r->Add("require_watertight", &require_watertight, "reject objects that stay open after repair");
  r->Add("parts_from_submeshes", &parts_from_submeshes, "label faces by their sub-mesh name");
  r->Add("threads", &threads, "worker threads (0: all cores)");
  r->Add(
      "min_extent", &validation.min_extent, "reject objects whose largest side is below this, m");
  r->Add(
      "max_extent", &validation.max_extent, "reject objects whose largest side is above this, m");
  r->Add("max_faces", &validation.max_faces, "reject meshes with more triangles than this");
  r->Add("merge_tolerance", &repair.merge_tolerance, "vertices closer than this are merged, m");
  r->Add("repair",
         &repair_mode,
         "basic (merge, orient, stitch, fill holes) | wrap (alpha wrap) | auto (basic, then wrap)");
  r->Add("wrap_alpha", &wrap.alpha_fraction, "alpha wrap: alpha as a share of the largest side");
  r->Add("wrap_offset", &wrap.offset_fraction, "alpha wrap: offset as a share of the largest side");
  r->Add("max_wrap_deviation",
         &wrap.max_deviation_fraction,
         "refuse a wrap farther from the input than this share of the largest side");
  r->Add("max_hole_fraction",
         &repair.max_hole_fraction,
         "fill holes whose border has at most this share of the mesh's edges (0: none)");
  r->Add("max_hole_edges",
         &repair.max_hole_edges,
         "and at most this many edges (0: no cap besides max_hole_fraction)");
  defaults.Register(r);
}

ObjectSetSummary RunImportObjects(const ImportObjectsOptions& options) {
  options.Check();
  size_t skipped = 0;
  const std::vector<ImportItem> items = ListMeshFiles(options, &skipped);
  spdlog::info("import: {} mesh files under {} ({} other files ignored)",
               items.size(),
               options.input_dir,
               skipped);
  std::vector<MeshImportReport> reports(items.size());
  ObjectResults results = BuildObjects(
      items.size(),
      options.threads,
      "import objects",
      [&](size_t k) { return items[k].relative; },
      [&](size_t k) {
        ObjectRecord record = ImportOne(items[k], options, &reports[k]);
        const MeshImportReport& report = reports[k];
        if (report.wrapped || report.repair.holes_filled > 0) {
          spdlog::info("{}: {}", items[k].relative, report.summary);  // new geometry: say so
        } else {
          spdlog::debug("{}: {}", items[k].relative, report.summary);
        }
        return record;
      });
  std::map<std::string, size_t> item_of_source;
  for (size_t k = 0; k < items.size(); ++k) item_of_source["import:" + items[k].relative] = k;
  for (const ObjectRecord& r : results.written) {
    const MeshImportReport& report = reports.at(item_of_source.at(r.source));
    results.repaired.emplace_back(r.id, report.watertight_by + ": " + report.summary);
  }
  return FinishObjectSet(
      options.output_dir, "import", OptionsToJson(options), options.defaults, results);
}

}  // namespace gf
