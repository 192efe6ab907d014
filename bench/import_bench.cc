// Importer benchmark: how many of a folder's mesh files become watertight objects, by which step,
// how far the alpha wraps stray from their input, and the time per mesh — one thread, one file at a
// time, exactly as `gf-datasets import` treats each file (ImportMesh).
//
//   build/bin/gf-bench-import [--input /usr/share/assimp/models] [--target_size 0.12] [--csv F]
//
// "Closed-looking" is decided on the loaded mesh alone, before any of the importer's repair that
// could close it: after merging coincident vertices and stitching duplicated edges (RepairMesh
// with hole filling off), at most `max_border_share` of its edges lie on a border, and its
// smallest bounding-box side is at least `min_thickness` of its largest (not a sheet or terrain).
// The figure the issue asks for is the share of those that import watertight.
#include "core/cli.h"
#include "core/file_utils.h"
#include "core/mesh_io.h"
#include "core/mesh_repair.h"
#include "core/options.h"
#include "datasets/object_set.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <stdexcept>
#include <vector>

namespace gf {
namespace {
namespace fs = std::filesystem;

struct BenchOptions {
  std::string input_dir = "/usr/share/assimp/models";
  // Folders below input_dir skipped by name (assimp's deliberately broken files, images, sources).
  std::vector<std::string> exclude = {"invalid", "ReferenceImages", "SourceFiles", "ParsingFiles"};
  std::string csv;  // per-file results; empty: none
  double max_border_share = 0.1;
  double min_thickness = 0.02;
  ImportObjectsOptions import;
  void Register(OptionRegistry* r) {
    r->Add("input", &input_dir, "folder searched recursively for mesh files");
    r->Add("exclude", &exclude, "comma-separated folder names to skip");
    r->Add("csv", &csv, "write one row per file here (empty: none)");
    r->Add(
        "max_border_share", &max_border_share, "closed-looking: border edges at most this share");
    r->Add("min_thickness", &min_thickness, "closed-looking: smallest side at least this share");
    r->Add("target_size", &import.target_size, "largest side of every object, m");
    r->Add("repair", &import.repair_mode, "basic | wrap | auto");
    r->Add("wrap_alpha", &import.wrap.alpha_fraction, "alpha as a share of the largest side");
    r->Add("wrap_offset", &import.wrap.offset_fraction, "offset as a share of the largest side");
    r->Add("max_wrap_deviation", &import.wrap.max_deviation_fraction, "share of the largest side");
  }
};

struct FileResult {
  std::string path;  // below input_dir
  std::string format;
  bool loaded = false;
  bool closed_looking = false;
  double border_share = 0.0;
  double thickness = 0.0;
  int faces = 0;
  std::string result;  // the step that closed it, or the error
  bool watertight = false;
  double deviation_mm = 0.0;  // of the wrap, when wrapped
  double seconds = 0.0;       // ImportMesh alone
};

double Now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

std::vector<std::string> MeshFiles(const BenchOptions& options) {
  std::vector<std::string> files;
  for (auto it = fs::recursive_directory_iterator(options.input_dir);
       it != fs::recursive_directory_iterator();
       ++it) {
    const std::string name = it->path().filename().string();
    if (it->is_directory() &&
        std::find(options.exclude.begin(), options.exclude.end(), name) != options.exclude.end()) {
      it.disable_recursion_pending();
      continue;
    }
    if (it->is_regular_file() && IsMeshFileExtension(it->path().string()))
      files.push_back(it->path().lexically_relative(options.input_dir).string());
  }
  std::sort(files.begin(), files.end());
  return files;
}

// The closed-looking test on the loaded mesh (scaled like the import).
void Classify(const std::string& path, const BenchOptions& options, FileResult* r) {
  TriangleMesh mesh = LoadMesh(path, MeshLoadOptions());
  r->loaded = true;
  const double extent = ComputeMassProperties(mesh).Extent().maxCoeff();
  if (options.import.target_size > 0.0 && extent > 0.0) {
    for (Eigen::Vector3d& v : mesh.vertices) v *= options.import.target_size / extent;
  }
  r->faces = static_cast<int>(mesh.faces.size());
  MeshRepairOptions merge_only;
  merge_only.max_hole_fraction = 0.0;
  MeshRepairReport report;
  const TriangleMesh merged = RepairMesh(mesh, merge_only, &report);
  const double edges = 1.5 * static_cast<double>(std::max<size_t>(1, merged.faces.size()));
  r->border_share = report.topology.boundary_edges / edges;
  const Eigen::Vector3d sides = ComputeMassProperties(merged).Extent();
  r->thickness = sides.maxCoeff() > 0.0 ? sides.minCoeff() / sides.maxCoeff() : 0.0;
  r->closed_looking = !merged.faces.empty() && r->border_share <= options.max_border_share &&
                      r->thickness >= options.min_thickness;
}

std::string CsvField(std::string text) {
  std::replace(text.begin(), text.end(), '"', '\'');
  return "\"" + text + "\"";
}

int Run(const BenchOptions& options) {
  options.import.repair.Check();
  options.import.wrap.Check();
  const std::vector<std::string> files = MeshFiles(options);
  std::printf(
      "import benchmark: %zu mesh files under %s, target size %.3f m, repair %s, 1 thread\n",
      files.size(),
      options.input_dir.c_str(),
      options.import.target_size,
      options.import.repair_mode.c_str());
  std::vector<FileResult> results;
  for (size_t k = 0; k < files.size(); ++k) {
    FileResult r;
    r.path = files[k];
    // The top folder (assimp's test models are sorted by format), else the extension.
    const fs::path relative(files[k]);
    r.format = relative.has_parent_path() ? relative.begin()->string() : LowerExtension(files[k]);
    const std::string full = (fs::path(options.input_dir) / files[k]).string();
    try {
      Classify(full, options, &r);
      MeshImportReport report;
      const double t0 = Now();
      ImportMesh(full, options.import, &report);
      r.seconds = Now() - t0;
      r.watertight = true;
      r.result = report.watertight_by;
      if (report.wrapped) r.deviation_mm = report.wrap.deviation * 1e3;
    } catch (const std::exception& e) {
      r.result = e.what();
    }
    std::fprintf(stderr,
                 "[%zu/%zu] %s: %s\n",
                 k + 1,
                 files.size(),
                 r.path.c_str(),
                 r.result.substr(0, 160).c_str());
    results.push_back(r);
  }

  // Per format: files, loaded, closed-looking, and how many of each imported watertight.
  struct Count {
    int files = 0, loaded = 0, closed = 0, closed_ok = 0, ok = 0;
  };
  std::map<std::string, Count> by_format;
  Count all;
  std::map<std::string, int> by_step;
  std::vector<double> seconds, deviations;
  for (const FileResult& r : results) {
    for (Count* c : {&by_format[r.format], &all}) {
      ++c->files;
      c->loaded += r.loaded;
      c->closed += r.closed_looking;
      c->closed_ok += r.closed_looking && r.watertight;
      c->ok += r.watertight;
    }
    if (r.watertight) {
      ++by_step[r.result];
      seconds.push_back(r.seconds);
      if (r.deviation_mm > 0.0) deviations.push_back(r.deviation_mm);
    }
  }
  std::printf(
      "\n| format | files | loaded | closed-looking | of those watertight | all watertight |\n");
  std::printf("|---|---|---|---|---|---|\n");
  for (const auto& [format, c] : by_format) {
    std::printf("| %s | %d | %d | %d | %d | %d |\n",
                format.c_str(),
                c.files,
                c.loaded,
                c.closed,
                c.closed_ok,
                c.ok);
  }
  std::printf("| **all** | %d | %d | %d | **%d (%.1f %%)** | %d |\n",
              all.files,
              all.loaded,
              all.closed,
              all.closed_ok,
              all.closed > 0 ? 100.0 * all.closed_ok / all.closed : 0.0,
              all.ok);
  std::printf("\nwatertight by step:");
  for (const auto& [step, n] : by_step) std::printf("  %s %d", step.c_str(), n);
  std::printf("\n");
  const auto quantile = [](std::vector<double> v, double q) {
    if (v.empty()) return 0.0;
    std::sort(v.begin(), v.end());
    return v[static_cast<size_t>(q * (v.size() - 1))];
  };
  double total = 0.0;
  for (double s : seconds) total += s;
  std::printf(
      "time per imported mesh: mean %.3f s, median %.3f s, 90th percentile %.2f s, max %.2f s\n",
      seconds.empty() ? 0.0 : total / seconds.size(),
      quantile(seconds, 0.5),
      quantile(seconds, 0.9),
      quantile(seconds, 1.0));
  std::printf(
      "wrap deviation (Hausdorff, wrap to input): median %.2f mm, max %.2f mm over %zu wraps "
      "(limit %.2f mm)\n",
      quantile(deviations, 0.5),
      quantile(deviations, 1.0),
      deviations.size(),
      options.import.wrap.max_deviation_fraction * options.import.target_size * 1e3);
  std::printf("\nclosed-looking files that did not import:\n");
  for (const FileResult& r : results) {
    if (r.closed_looking && !r.watertight)
      std::printf("  %s: %s\n", r.path.c_str(), r.result.substr(0, 200).c_str());
  }
  if (!options.csv.empty()) {
    const std::string partial = options.csv + ".partial";
    {
      std::ofstream out(partial);
      out << "path,format,loaded,faces,border_share,thickness,closed_looking,watertight,result,"
             "deviation_mm,seconds\n";
      for (const FileResult& r : results) {
        out << CsvField(r.path) << ',' << r.format << ',' << r.loaded << ',' << r.faces << ','
            << r.border_share << ',' << r.thickness << ',' << r.closed_looking << ','
            << r.watertight << ',' << CsvField(r.result) << ',' << r.deviation_mm << ','
            << r.seconds << '\n';
      }
      if (!out) throw std::runtime_error(partial + ": cannot be written");
    }
    fs::rename(partial, options.csv);
  }
  return 0;
}

}  // namespace
}  // namespace gf

int main(int argc, char** argv) {
  gf::BenchOptions options;
  options.import.target_size = 0.12;
  options.import.recenter = true;
  return gf::RunCommandLine(
      "gf-bench-import",
      "Imports every mesh file of a folder (default: Debian's assimp-testmodels) one by one and "
      "reports how many become watertight objects, by which step, and the time per mesh.",
      argc,
      argv,
      1,
      [&](gf::OptionRegistry* r) { options.Register(r); },
      [&] { return gf::Run(options); });
}
