// Mesh repair with CGAL Polygon Mesh Processing, keeping per-face part labels.
#pragma once

#include "core/mesh.h"

#include <string>

namespace gf {

struct MeshRepairOptions {
  // Vertices closer than this (m) are merged: snaps the float noise of STL/OBJ exports.
  double merge_tolerance = 1e-7;
  void Check() const;
};

struct MeshRepairReport {
  int merged_vertices = 0;             // vertices removed by merging duplicates
  int removed_degenerate_faces = 0;    // repeated vertex or zero area
  int removed_duplicate_faces = 0;     // the same three vertices as an earlier face
  int split_nonmanifold_vertices = 0;  // points CGAL duplicated to make the soup orientable
  int boundary_edges_before = 0;       // after merging, before stitching
  int stitched_boundary_edges = 0;     // border edges closed by stitching
  bool reversed_orientation = false;   // some or all faces were flipped to face outwards
  MeshTopology topology;               // of the result
  std::string Summary() const;
};

// Merges duplicate vertices, drops degenerate and duplicate faces, orients the faces consistently
// (CGAL orient_polygon_soup), stitches borders (stitch_borders) and, when the result is closed,
// orients it to bound a volume with outward normals (orient_to_bound_a_volume). Part labels follow
// their faces. The result may still be open or non-manifold: check report->topology.IsWatertight().
TriangleMesh RepairMesh(const TriangleMesh& input,
                        const MeshRepairOptions& options,
                        MeshRepairReport* report);

}  // namespace gf
