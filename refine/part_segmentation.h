// Part labels for clouds that come without them, so the handover classifier can still tell the
// handle from the rest.
//
// - A mesh of the object in the cloud's frame with part labels (an object PLY from gf-datasets):
//   every cloud point takes the label of its closest face.
// - A mesh without labels: CGAL's shape-diameter-function segmentation (sdf_values, then
//   segmentation_from_sdf_values: soft clustering of the SDF plus a graph cut) splits it into
//   parts; the thinnest or the thickest part (by mean SDF; `handle_rule`, by category: thinnest
//   for a hammer, thickest for a spatula or a mug) among parts covering at least 3 % of the area
//   is named "handle", the others "part<k>". Then the points take labels as above. This is a
//   heuristic: it holds for the procedural hammer, spatula and mug (tests), not for every shape.
// A bare cloud with no mesh cannot be segmented this way (the SDF needs a surface).
#pragma once

#include "core/mesh.h"

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

namespace gf {

struct SdfSegmentationOptions {
  int clusters = 2;         // Gaussian mixture components of the SDF values
  double smoothing = 0.02;  // graph-cut smoothness λ in [0, 1]
  // Which part is the handle: "thinnest" (a hammer's handle is thinner than its head) or
  // "thickest" (a spatula's handle is thicker than its blade, a mug's than its wall).
  std::string handle_rule = "thickest";
  double min_area_fraction =
      0.03;  // parts smaller than this share of the area are never the handle
};

struct SdfSegmentation {
  std::vector<int> face_segment;     // one per face
  std::vector<double> segment_sdf;   // mean normalised SDF per segment (area-weighted)
  std::vector<double> segment_area;  // m²
  int handle = -1;                   // the segment named "handle"
};

// Throws std::invalid_argument for an empty mesh.
SdfSegmentation SegmentMeshBySdf(const TriangleMesh& mesh, const SdfSegmentationOptions& options);
// Writes the segmentation into mesh->face_parts / part_names ("handle", "part<k>").
void ApplySegmentation(const SdfSegmentation& segmentation, TriangleMesh* mesh);

// The part label of the face closest to each point (mesh must carry face_parts).
std::vector<int32_t> LabelPointsFromMesh(const TriangleMesh& mesh,
                                         const std::vector<Eigen::Vector3f>& points);

}  // namespace gf
