#include "datasets/procedural.h"

#include "core/rng.h"
#include "datasets/procedural_internal.h"
#include "datasets/shape_builders.h"

#include <spdlog/spdlog.h>

#include <stdexcept>

namespace gf {
namespace {

// Empty when the options are usable, else a sentence naming the bad field.
std::string OptionsProblem(const ProceduralObjectOptions& options) {
  if (options.angular_segments < 8 || options.angular_segments > 512) {
    return "angular_segments must be in [8, 512], got " + std::to_string(options.angular_segments);
  }
  if (options.curve_segments < 2 || options.curve_segments > 256) {
    return "curve_segments must be in [2, 256], got " + std::to_string(options.curve_segments);
  }
  // Below a few millimetres a 0.2 m box would get tens of thousands of faces.
  if (!(options.box_max_edge == 0.0 ||
        (options.box_max_edge >= 0.002 && options.box_max_edge <= 1.0))) {
    return "box_max_edge must be 0 or in [0.002, 1] m, got " + std::to_string(options.box_max_edge);
  }
  return "";
}

}  // namespace

const std::vector<std::string>& ObjectCategoryNames() {
  static const std::vector<std::string> names = {"mug",
                                                 "hammer",
                                                 "bottle",
                                                 "box",
                                                 "cylinder",
                                                 "scissors",
                                                 "spatula",
                                                 "fork",
                                                 "pan",
                                                 "bowl",
                                                 "composite"};
  return names;
}

const std::vector<ObjectCategory>& AllObjectCategories() {
  static const std::vector<ObjectCategory> categories = {ObjectCategory::kMug,
                                                         ObjectCategory::kHammer,
                                                         ObjectCategory::kBottle,
                                                         ObjectCategory::kBox,
                                                         ObjectCategory::kCylinder,
                                                         ObjectCategory::kScissors,
                                                         ObjectCategory::kSpatula,
                                                         ObjectCategory::kFork,
                                                         ObjectCategory::kPan,
                                                         ObjectCategory::kBowl,
                                                         ObjectCategory::kComposite};
  return categories;
}

const std::vector<ObjectCategory>& PaperObjectCategories() {
  static const std::vector<ObjectCategory> categories = [] {
    std::vector<ObjectCategory> paper;
    for (const ObjectCategory c : AllObjectCategories()) {
      if (c != ObjectCategory::kComposite) paper.push_back(c);
    }
    return paper;
  }();
  return categories;
}

std::string ToString(ObjectCategory category) {
  const int index = static_cast<int>(category);
  const std::vector<std::string>& names = ObjectCategoryNames();
  if (index < 0 || index >= static_cast<int>(names.size())) {
    throw std::invalid_argument("ToString: unknown ObjectCategory " + std::to_string(index));
  }
  return names[index];
}

ObjectCategory ParseObjectCategory(const std::string& name) {
  const std::vector<std::string>& names = ObjectCategoryNames();
  for (size_t i = 0; i < names.size(); ++i) {
    if (names[i] == name) return AllObjectCategories()[i];
  }
  std::string valid;
  for (const std::string& n : names) valid += (valid.empty() ? "" : ", ") + n;
  throw std::invalid_argument("unknown object category '" + name + "'; valid names: " + valid);
}

const std::vector<std::string>& CategoryPartNames(ObjectCategory category) {
  static const std::vector<std::vector<std::string>> parts = {{"body", "handle"},     // mug
                                                              {"head", "handle"},     // hammer
                                                              {"body", "neck"},       // bottle
                                                              {"body"},               // box
                                                              {"body"},               // cylinder
                                                              {"blades", "handles"},  // scissors
                                                              {"blade", "handle"},    // spatula
                                                              {"tines", "handle"},    // fork
                                                              {"body", "handle"},     // pan
                                                              {"body"},               // bowl
                                                              {"body"}};              // composite
  return parts.at(static_cast<size_t>(category));
}

std::vector<double> CategoryPartDensities(ObjectCategory category) {
  switch (category) {
    case ObjectCategory::kHammer:
      return {7850.0, 700.0};  // head, handle
    case ObjectCategory::kScissors:
      return {7850.0, 1200.0};  // blades, handles
    default:
      return {};
  }
}

bool ProceduralObjectOptions::Check() const {
  const std::string problem = OptionsProblem(*this);
  if (problem.empty()) return true;
  spdlog::error("ProceduralObjectOptions: {}", problem);
  return false;
}

ProceduralObject GenerateProceduralObject(ObjectCategory category,
                                          uint64_t seed,
                                          const ProceduralObjectOptions& options) {
  const std::string problem = OptionsProblem(options);
  if (!problem.empty()) throw std::invalid_argument("ProceduralObjectOptions: " + problem);
  const std::string name = ToString(category);
  Rng rng(seed, HashString(name), 0);
  ProceduralObject object;
  procedural_internal::ParameterSampler draw(&rng, &object.parameters);
  namespace pi = procedural_internal;
  switch (category) {
    case ObjectCategory::kMug:
      object.mesh = pi::BuildMug(options, &draw);
      break;
    case ObjectCategory::kHammer:
      object.mesh = pi::BuildHammer(options, &draw);
      break;
    case ObjectCategory::kBottle:
      object.mesh = pi::BuildBottle(options, &draw);
      break;
    case ObjectCategory::kBox:
      object.mesh = pi::BuildBoxObject(options, &draw);
      break;
    case ObjectCategory::kCylinder:
      object.mesh = pi::BuildCylinder(options, &draw);
      break;
    case ObjectCategory::kScissors:
      object.mesh = pi::BuildScissors(options, &draw);
      break;
    case ObjectCategory::kSpatula:
      object.mesh = pi::BuildSpatula(options, &draw);
      break;
    case ObjectCategory::kFork:
      object.mesh = pi::BuildFork(options, &draw);
      break;
    case ObjectCategory::kPan:
      object.mesh = pi::BuildPan(options, &draw);
      break;
    case ObjectCategory::kBowl:
      object.mesh = pi::BuildBowl(options, &draw);
      break;
    case ObjectCategory::kComposite:
      object.mesh = pi::BuildComposite(options, &draw);
      break;
  }
  RestOnGround(&object.mesh);
  RemoveZeroAreaFaces(&object.mesh);

  // Downstream stages trust these properties without re-checking, so a violation is a bug here.
  const std::string where = name + " seed " + std::to_string(seed);
  const MeshTopology topology = ComputeTopology(object.mesh);
  if (!topology.IsWatertight()) {
    throw std::logic_error("GenerateProceduralObject: " + where + " is not watertight (" +
                           std::to_string(topology.boundary_edges) + " boundary, " +
                           std::to_string(topology.nonmanifold_edges) + " non-manifold, " +
                           std::to_string(topology.misoriented_edges) + " misoriented edges, " +
                           std::to_string(topology.degenerate_faces) + " degenerate faces)");
  }
  if (object.mesh.part_names != CategoryPartNames(category)) {
    throw std::logic_error("GenerateProceduralObject: " + where + " has unexpected part names");
  }
  std::vector<int> faces_per_part(object.mesh.part_names.size(), 0);
  for (const int part : object.mesh.face_parts) ++faces_per_part.at(part);
  for (size_t i = 0; i < faces_per_part.size(); ++i) {
    if (faces_per_part[i] == 0) {
      throw std::logic_error("GenerateProceduralObject: " + where + " part '" +
                             object.mesh.part_names[i] + "' has no faces");
    }
  }
  return object;
}

double GetParameter(const ProceduralObject& object, const std::string& name) {
  for (const auto& [key, value] : object.parameters) {
    if (key == name) return value;
  }
  throw std::out_of_range("GetParameter: no parameter '" + name + "'");
}

}  // namespace gf
