// Procedural household objects for the paper's ten categories.
//
// GenerateProceduralObject draws one object's shape parameters from household size ranges (see
// docs/procedural_objects.md) and builds a watertight, part-labelled mesh from the primitives in
// datasets/shape_builders.h.
//
// Frame (all categories): metres; z up; the object rests on z = 0 (its lowest vertex is exactly at
// 0) and its axis-aligned bounding box is centred on x = y = 0. Upright objects (mug, bottle, box,
// cylinder, pan, bowl) stand with their axis on z; long objects (hammer, scissors, spatula, fork)
// lie flat with their length along x, the working end (head, tips, blade, tines) towards +x. The
// pan's and the mug's handles point along +x. Composite objects have no preferred axis: they keep
// the random orientation they were built in, resting on their lowest point.
//
// Reproducibility: the mesh depends only on (category, seed, options). Randomness comes from
// gf::Rng keyed by (seed, HashString(category name), 0), geometry avoids libm trigonometry and CGAL
// is run on exact arithmetic, so the same inputs give bit-identical vertices, faces and labels on
// any machine and thread count (given IEEE doubles without fused multiply-add contraction, which is
// GCC's default for -std=c++17).
#pragma once

#include "core/mesh.h"

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace gf {

enum class ObjectCategory {
  kMug,
  kHammer,
  kBottle,
  kBox,
  kCylinder,
  kScissors,
  kSpatula,
  kFork,
  kPan,
  kBowl,
  kComposite  // random unions of primitives (datasets/procedural_composite.cc), not a paper
              // category
};

// "mug", "hammer", "bottle", "box", "cylinder", "scissors", "spatula", "fork", "pan", "bowl",
// "composite": in enum order, so ObjectCategoryNames()[static_cast<int>(c)] == ToString(c).
const std::vector<std::string>& ObjectCategoryNames();
// All categories in enum order.
const std::vector<ObjectCategory>& AllObjectCategories();
// The paper's ten household categories (all but composite): the default object set.
const std::vector<ObjectCategory>& PaperObjectCategories();
std::string ToString(ObjectCategory category);
// Inverse of ToString; throws std::invalid_argument listing the valid names.
ObjectCategory ParseObjectCategory(const std::string& name);

// Part names per category, in the order they appear in TriangleMesh::part_names (e.g. mug: "body",
// "handle").
const std::vector<std::string>& CategoryPartNames(ObjectCategory category);
// Densities (kg/m³) of a category's parts, in CategoryPartNames' order, for the categories whose
// parts are usually of different materials: hammer (steel head 7,850, wooden handle 700) and
// scissors (steel blades 7,850, plastic handles 1,200). Empty for the others (uniform).
std::vector<double> CategoryPartDensities(ObjectCategory category);

struct ProceduralObjectOptions {
  // Vertices around every revolved body (mug, bottle, cylinder, pan, bowl), every tube (mug handle,
  // round hammer and spatula handles) and every full ellipse in an outline (scissors' finger
  // rings). The volume of a revolved body is n sin(2 pi / n) / (2 pi) of the smooth one: 0.9971
  // at 48.
  int angular_segments = 48;
  // Segments along each curved profile or path piece: bowl walls, bottle shoulder, the mug handle's
  // arc, rounded outline corners.
  int curve_segments = 16;
  // Longest edge (m) on the flat sides of boxes (box, hammer head and flat handles, pan handle); 0
  // keeps two triangles per side. A grid keeps box triangles close in size to the rest of the
  // dataset, which area-weighted point sampling and per-face labels benefit from.
  double box_max_edge = 0.02;

  // True when every field is in range; otherwise logs the offending field with spdlog::error and
  // returns false. GenerateProceduralObject throws std::invalid_argument with the same message.
  bool Check() const;
};

struct ProceduralObject {
  TriangleMesh mesh;  // watertight, labelled, metres; z up, resting on z = 0, centred in x,y
  // The drawn shape parameters, in draw order: lengths in metres, counts and 0/1 flags as numbers.
  std::vector<std::pair<std::string, double>> parameters;
};

// Same (category, seed, options) -> bit-identical mesh on any machine / thread count. Throws
// std::invalid_argument for bad options and std::logic_error if the built mesh is not watertight or
// lacks a part (a generator bug, never expected).
ProceduralObject GenerateProceduralObject(ObjectCategory category,
                                          uint64_t seed,
                                          const ProceduralObjectOptions& options);

// Value of a named drawn parameter; throws std::out_of_range when the object has no such parameter.
double GetParameter(const ProceduralObject& object, const std::string& name);

}  // namespace gf
