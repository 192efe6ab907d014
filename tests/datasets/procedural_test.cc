#include "datasets/procedural.h"

#include "core/transform.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <map>
#include <stdexcept>
#include <thread>

namespace gf {
namespace {

constexpr int kSeedsPerCategory = 20;

// Volume ratio of an n-segment revolved (or round-tube) solid to the smooth one; exact for
// polygonal profiles because every ring is a regular n-gon and the facets between rings are planar.
double PolygonFactor(int n) { return n * std::sin(2.0 * kPi / n) / (2.0 * kPi); }

struct AxisRange {
  double lo, hi;
};
// Bounding-box extent per axis (x, y, z) implied by the drawn parameter ranges; see
// docs/procedural_objects.md for how each follows from the parameters.
const std::map<ObjectCategory, std::array<AxisRange, 3>>& ExpectedExtents() {
  static const std::map<ObjectCategory, std::array<AxisRange, 3>> extents = {
      {ObjectCategory::kMug, {{{0.098, 0.135}, {0.07, 0.09}, {0.08, 0.11}}}},
      {ObjectCategory::kHammer, {{{0.272, 0.36}, {0.09, 0.13}, {0.022, 0.03}}}},
      {ObjectCategory::kBottle, {{{0.06, 0.09}, {0.06, 0.09}, {0.18, 0.28}}}},
      {ObjectCategory::kBox, {{{0.04, 0.2}, {0.04, 0.2}, {0.04, 0.2}}}},
      {ObjectCategory::kCylinder, {{{0.04, 0.1}, {0.04, 0.1}, {0.06, 0.25}}}},
      {ObjectCategory::kScissors, {{{0.15, 0.22}, {0.037, 0.056}, {0.004, 0.007}}}},
      {ObjectCategory::kSpatula, {{{0.25, 0.33}, {0.06, 0.09}, {0.006, 0.025}}}},
      {ObjectCategory::kFork, {{{0.17, 0.21}, {0.022, 0.03}, {0.003, 0.005}}}},
      {ObjectCategory::kPan, {{{0.33, 0.5}, {0.18, 0.28}, {0.04, 0.06}}}},
      {ObjectCategory::kBowl, {{{0.12, 0.2}, {0.12, 0.2}, {0.05, 0.08}}}},
      // The largest side is the drawn size (0.06-0.2 m), the others anything below it.
      {ObjectCategory::kComposite, {{{0.003, 0.2}, {0.003, 0.2}, {0.003, 0.2}}}},
  };
  return extents;
}

struct VolumeEstimate {
  double expected = 0.0;
  double relative_tolerance = 0.0;
};

// Analytic volume from the drawn parameters, with a tolerance that reflects what the analytic
// formula leaves out (curve sampling, overlaps of fused parts). Angular sampling is included
// exactly via PolygonFactor. Returns expected = 0 when there is no closed form (flat outlines).
VolumeEstimate AnalyticVolume(ObjectCategory category, const ProceduralObject& object, int n) {
  const auto p = [&](const char* name) { return GetParameter(object, name); };
  const double f = PolygonFactor(n);
  switch (category) {
    case ObjectCategory::kCylinder:
      return {f * kPi * p("radius") * p("radius") * p("height"), 1e-12};
    case ObjectCategory::kBox:
      return {p("size_x") * p("size_y") * p("size_z"), 1e-12};
    case ObjectCategory::kBottle: {
      const double R = p("radius"), rn = p("neck_radius"), rc = p("cap_radius");
      const double ls = p("shoulder_length"), ln = p("neck_length"), hc = p("cap_height");
      const double hb = p("height") - ln - ls;
      const double d = R - rn;
      // Cosine shoulder r = rn + d (1 + cos pi u) / 2: the integral of r^2 is rn^2 + rn d + 3/8
      // d^2.
      const double volume =
          R * R * hb + ls * (rn * rn + rn * d + 0.375 * d * d) + rn * rn * (ln - hc) + rc * rc * hc;
      // The 16 shoulder chords lie inside the convex part of the cosine and outside the concave
      // part; the net error is a small fraction of the shoulder (<= 1/8 of the volume): 0.1 %.
      return {f * kPi * volume, 1e-3};
    }
    case ObjectCategory::kBowl: {
      const double R = p("radius"), H = p("height"), w = p("wall"), b = p("bottom");
      const double rf = p("foot_radius");
      const double A = R - rf;
      // Solid under a quarter ellipse offset by the foot: H (rf^2 + rf A pi/2 + 2/3 A^2).
      const auto solid = [&](double reach, double h) {
        return h * (rf * rf + rf * reach * kPi / 2.0 + 2.0 / 3.0 * reach * reach);
      };
      // Chords on both walls (16 per quarter ellipse) cut a sagitta of about (pi/32)^2/8 = 0.12 %
      // of the radius off the outer solid and off the cavity; most of it cancels in the shell, the
      // rest stays under 0.3 %.
      return {f * kPi * (solid(A, H) - solid(A - w, H - b)), 3e-3};
    }
    case ObjectCategory::kMug: {
      const double R = p("radius"), H = p("height"), w = p("wall"), b = p("bottom");
      const double body = f * kPi * (R * R * H - (R - w) * (R - w) * (H - b));
      const double a = p("handle_half_height"), c = p("handle_reach"), rt = p("handle_tube_radius");
      // Outside the wall the handle is two stems and half an ellipse (Ramanujan's perimeter).
      const double half_ellipse =
          0.5 * kPi * (3.0 * (a + c) - std::sqrt((3.0 * a + c) * (a + 3.0 * c)));
      const double handle = f * kPi * rt * rt * (2.0 * p("handle_stem") + half_ellipse);
      // Left out: the chordal arc (32 segments), the wall's curvature where the stems enter it, and
      // the slightly longer outer side of the ring joints. Together well under 0.5 %.
      return {body + handle, 5e-3};
    }
    case ObjectCategory::kPan: {
      const double R = p("radius"), H = p("height"), w = p("wall"), b = p("bottom");
      const double body = f * kPi * (R * R * H - (R - w) * (R - w) * (H - b));
      const double wh = p("handle_width"), th = p("handle_thickness");
      // The handle box starts mid-wall; the wall's curvature across the handle width adds back at
      // most handle_width^2 / (8 R) <= 1.3 mm of overlap depth, about 0.05 % of the total.
      return {body + wh * th * p("handle_length"), 1e-3};
    }
    case ObjectCategory::kHammer: {
      const double w = p("handle_width"), t = p("handle_thickness");
      const double section = p("handle_round") != 0.0 ? f * kPi * 0.25 * w * t : w * t;
      // The handle ends mid-head and lies inside the head's cross-section: exact.
      return {p("head_width") * p("head_length") * p("head_height") + section * p("handle_length"),
              1e-9};
    }
    default:
      return {};
  }
}

int CountParts(const TriangleMesh& mesh, int part) {
  int count = 0;
  for (const int p : mesh.face_parts) count += p == part ? 1 : 0;
  return count;
}

TEST(ObjectCategory, NamesRoundTripAndBadNamesAreRejected) {
  const std::vector<std::string> expected = {"mug",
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
  EXPECT_EQ(ObjectCategoryNames(), expected);
  ASSERT_EQ(PaperObjectCategories().size(), 10u);
  for (const ObjectCategory c : PaperObjectCategories()) EXPECT_NE(c, ObjectCategory::kComposite);
  for (const ObjectCategory c : AllObjectCategories()) {
    EXPECT_EQ(ParseObjectCategory(ToString(c)), c);
  }
  try {
    ParseObjectCategory("spoon");
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("spoon"), std::string::npos);
    for (const std::string& name : expected)
      EXPECT_NE(message.find(name), std::string::npos) << name;
  }
  EXPECT_THROW(ParseObjectCategory("Mug"), std::invalid_argument);
  EXPECT_THROW(ParseObjectCategory(""), std::invalid_argument);
}

TEST(ProceduralObjectOptions, CheckRejectsOutOfRangeFields) {
  EXPECT_TRUE(ProceduralObjectOptions{}.Check());
  ProceduralObjectOptions options;
  options.angular_segments = 4;
  EXPECT_FALSE(options.Check());
  EXPECT_THROW(GenerateProceduralObject(ObjectCategory::kMug, 1, options), std::invalid_argument);
  options = {};
  options.curve_segments = 1;
  EXPECT_FALSE(options.Check());
  options = {};
  options.box_max_edge = -0.01;
  EXPECT_FALSE(options.Check());
  options.box_max_edge = 0.0005;
  EXPECT_FALSE(options.Check());
  options.box_max_edge = 0.0;
  EXPECT_TRUE(options.Check());
}

TEST(GenerateProceduralObject, EveryCategoryIsWatertightSizedLabelledAndGrounded) {
  const ProceduralObjectOptions options;
  std::cout << std::fixed << std::setprecision(6);
  for (const ObjectCategory category : AllObjectCategories()) {
    const std::string name = ToString(category);
    const std::vector<std::string>& parts = CategoryPartNames(category);
    const std::array<AxisRange, 3>& extents = ExpectedExtents().at(category);
    size_t min_faces = SIZE_MAX, max_faces = 0;
    double total_ms = 0.0, min_volume = 1e9, max_volume = 0.0;
    double min_ratio = 1e9, max_ratio = 0.0;  // volume / analytic estimate
    for (uint64_t seed = 1; seed <= kSeedsPerCategory; ++seed) {
      SCOPED_TRACE(name + " seed " + std::to_string(seed));
      const auto start = std::chrono::steady_clock::now();
      const ProceduralObject object = GenerateProceduralObject(category, seed, options);
      total_ms +=
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
              .count();
      const TriangleMesh& mesh = object.mesh;
      ASSERT_TRUE(ComputeTopology(mesh).IsWatertight());
      min_faces = std::min(min_faces, mesh.NumFaces());
      max_faces = std::max(max_faces, mesh.NumFaces());
      EXPECT_GE(mesh.NumFaces(), 100u);
      EXPECT_LE(mesh.NumFaces(), 10000u);

      EXPECT_EQ(mesh.part_names, parts);
      ASSERT_EQ(mesh.face_parts.size(), mesh.NumFaces());
      for (size_t i = 0; i < parts.size(); ++i) EXPECT_GT(CountParts(mesh, static_cast<int>(i)), 0);

      const MassProperties props = ComputeMassProperties(mesh);
      EXPECT_EQ(props.bbox_min.z(), 0.0);
      EXPECT_NEAR(props.bbox_min.x() + props.bbox_max.x(), 0.0, 1e-12);
      EXPECT_NEAR(props.bbox_min.y() + props.bbox_max.y(), 0.0, 1e-12);
      const Eigen::Vector3d extent = props.Extent();
      for (int axis = 0; axis < 3; ++axis) {
        EXPECT_GE(extent[axis], extents[axis].lo - 1e-9) << "axis " << axis;
        EXPECT_LE(extent[axis], extents[axis].hi + 1e-9) << "axis " << axis;
        EXPECT_LE(extent[axis], 0.5);
      }
      // Flat objects are thinner than 1 cm by design (a fork is 3-5 mm thick), so the 1 cm floor
      // applies to the largest side only.
      EXPECT_GE(extent.maxCoeff(), 0.01);
      EXPECT_GE(extent.minCoeff(), 0.003 - 1e-9);

      EXPECT_GT(props.volume, 0.0);
      min_volume = std::min(min_volume, props.volume);
      max_volume = std::max(max_volume, props.volume);
      const VolumeEstimate estimate = AnalyticVolume(category, object, options.angular_segments);
      if (estimate.expected > 0.0) {
        const double ratio = props.volume / estimate.expected;
        EXPECT_NEAR(ratio, 1.0, estimate.relative_tolerance);
        min_ratio = std::min(min_ratio, ratio);
        max_ratio = std::max(max_ratio, ratio);
      } else if (category != ObjectCategory::kComposite) {  // its own test checks composites
        // Flat outlines: the solid fills a plausible share of its bounding box.
        const double fill = props.volume / extent.prod();
        EXPECT_GT(fill, 0.1);
        EXPECT_LT(fill, 0.8);
      }
    }
    std::cout << "[ stats    ] " << std::setw(8) << name << " faces " << min_faces << "-"
              << max_faces << "  volume " << min_volume * 1e6 << "-" << max_volume * 1e6
              << " cm^3  " << total_ms / kSeedsPerCategory << " ms/object";
    if (max_ratio > 0.0) std::cout << "  volume/analytic " << min_ratio << "-" << max_ratio;
    std::cout << "\n";
  }
}

TEST(GenerateProceduralObject, CompositesAreOnePieceOfTheirDrawnSizeAndVary) {
  std::map<int, int> objects_per_part_count;
  std::map<int, int> primitives_per_kind;
  int carved = 0;
  for (uint64_t seed = 1; seed <= 30; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    const ProceduralObject object = GenerateProceduralObject(ObjectCategory::kComposite, seed, {});
    const TriangleMesh& mesh = object.mesh;
    ASSERT_TRUE(ComputeTopology(mesh).IsWatertight());
    const MassProperties props = ComputeMassProperties(mesh);
    EXPECT_NEAR(props.Extent().maxCoeff(), GetParameter(object, "size"), 1e-9);
    // Not a thin shell nor a filled box: between 2 % and 90 % of its bounding box.
    const double fill = props.volume / props.Extent().prod();
    EXPECT_GT(fill, 0.02);
    EXPECT_LT(fill, 0.9);
    // The last attempt's draws describe the mesh (earlier attempts were discarded).
    std::string attempt;
    for (const auto& [name, value] : object.parameters) {
      if (name.size() > 7 && name.compare(name.size() - 6, 6, "_parts") == 0) {
        attempt = name.substr(0, name.size() - 5);
      }
    }
    ASSERT_FALSE(attempt.empty());
    const int parts = static_cast<int>(GetParameter(object, attempt + "parts"));
    ++objects_per_part_count[parts];
    for (int p = 0; p < parts; ++p) {
      ++primitives_per_kind[static_cast<int>(
          GetParameter(object, attempt + "p" + std::to_string(p) + "_kind"))];
    }
    carved += GetParameter(object, attempt + "carve") != 0.0;
  }
  EXPECT_EQ(objects_per_part_count.size(), 3u);  // 2, 3 and 4 primitives
  EXPECT_EQ(primitives_per_kind.size(), 4u);     // box, cylinder, superquadric, tube
  EXPECT_GE(carved, 3);
  EXPECT_LE(carved, 20);
}

TEST(GenerateProceduralObject, SpatulaVolumeLiesBetweenItsParts) {
  for (uint64_t seed = 1; seed <= kSeedsPerCategory; ++seed) {
    const ProceduralObject object = GenerateProceduralObject(ObjectCategory::kSpatula, seed, {});
    const auto p = [&](const char* name) { return GetParameter(object, name); };
    const double w = p("handle_width");
    const bool round = p("handle_round") != 0.0;
    const double section =
        round ? PolygonFactor(48) * kPi * 0.25 * w * w : w * p("handle_thickness");
    const double handle_outside = section * (p("length") - p("blade_length"));
    const double blade_box = p("blade_width") * p("blade_length") * p("blade_thickness");
    const double volume = ComputeMassProperties(object.mesh).volume;
    // The blade is its bounding rectangle minus the taper and rounded corners (at most 25 %).
    EXPECT_GT(volume, handle_outside + 0.75 * blade_box) << seed;
    EXPECT_LT(volume, handle_outside + section * p("handle_overlap") + blade_box) << seed;
  }
}

// Shape seeds of `gf-datasets generate --categories hammer --per_category 200` (seed 0) whose
// union left two slivers that RestOnGround's shift flattened to zero area: they were rejected as
// not watertight until GenerateProceduralObject removed such faces.
TEST(GenerateProceduralObject, HammersWhoseUnionLeftZeroAreaSliversAreWatertight) {
  for (const uint64_t seed : {5197683058465205437ull,
                              557048137018385207ull,
                              8077187556283376664ull,
                              16882422022839628044ull}) {
    SCOPED_TRACE(seed);
    const ProceduralObject object = GenerateProceduralObject(ObjectCategory::kHammer, seed, {});
    EXPECT_TRUE(ComputeTopology(object.mesh).IsWatertight());
    EXPECT_EQ(object.mesh.face_parts.size(), object.mesh.NumFaces());
    EXPECT_GT(ComputeMassProperties(object.mesh).volume, 0.0);
  }
}

TEST(GenerateProceduralObject, SameSeedIsBitIdenticalDifferentSeedsDiffer) {
  for (const ObjectCategory category : AllObjectCategories()) {
    SCOPED_TRACE(ToString(category));
    const ProceduralObject a = GenerateProceduralObject(category, 7, {});
    const ProceduralObject b = GenerateProceduralObject(category, 7, {});
    const ProceduralObject c = GenerateProceduralObject(category, 8, {});
    EXPECT_EQ(a.mesh.vertices, b.mesh.vertices);
    EXPECT_EQ(a.mesh.faces, b.mesh.faces);
    EXPECT_EQ(a.mesh.face_parts, b.mesh.face_parts);
    EXPECT_EQ(a.mesh.part_names, b.mesh.part_names);
    EXPECT_EQ(a.parameters, b.parameters);
    EXPECT_NE(a.parameters, c.parameters);
    EXPECT_NE(a.mesh.vertices, c.mesh.vertices);
  }
}

TEST(GenerateProceduralObject, ThreadCountDoesNotChangeTheResult) {
  const std::vector<ObjectCategory>& categories = AllObjectCategories();
  std::vector<ProceduralObject> serial;
  for (const ObjectCategory category : categories)
    serial.push_back(GenerateProceduralObject(category, 3, {}));
  std::vector<ProceduralObject> parallel(categories.size());
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&, t] {
      for (size_t i = t; i < categories.size(); i += 4) {
        parallel[i] = GenerateProceduralObject(categories[i], 3, {});
      }
    });
  }
  for (std::thread& thread : threads) thread.join();
  for (size_t i = 0; i < categories.size(); ++i) {
    EXPECT_EQ(serial[i].mesh.vertices, parallel[i].mesh.vertices) << ToString(categories[i]);
    EXPECT_EQ(serial[i].mesh.faces, parallel[i].mesh.faces) << ToString(categories[i]);
    EXPECT_EQ(serial[i].mesh.face_parts, parallel[i].mesh.face_parts) << ToString(categories[i]);
  }
}

TEST(GenerateProceduralObject, CoarseAndFineOptionsStayWatertight) {
  ProceduralObjectOptions coarse;
  coarse.angular_segments = 12;
  coarse.curve_segments = 3;
  coarse.box_max_edge = 0.0;
  ProceduralObjectOptions fine;
  fine.angular_segments = 96;
  fine.curve_segments = 32;
  fine.box_max_edge = 0.01;
  for (const ObjectCategory category : AllObjectCategories()) {
    for (uint64_t seed = 100; seed < 103; ++seed) {
      SCOPED_TRACE(ToString(category) + " seed " + std::to_string(seed));
      const ProceduralObject a = GenerateProceduralObject(category, seed, coarse);
      EXPECT_TRUE(ComputeTopology(a.mesh).IsWatertight());
      EXPECT_GT(ComputeMassProperties(a.mesh).volume, 0.0);
    }
    const ProceduralObject b = GenerateProceduralObject(category, 100, fine);
    EXPECT_TRUE(ComputeTopology(b.mesh).IsWatertight());
    // Options change only the tessellation, never the drawn parameters.
    EXPECT_EQ(b.parameters, GenerateProceduralObject(category, 100, coarse).parameters);
  }
}

}  // namespace
}  // namespace gf
