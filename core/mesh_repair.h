// Mesh repair with CGAL Polygon Mesh Processing, keeping per-face part labels.
#pragma once

#include "core/mesh.h"

#include <string>

namespace gf {

struct MeshRepairOptions {
  // Vertices closer than this (m) are merged: snaps the float noise of STL/OBJ exports.
  double merge_tolerance = 1e-7;
  // Holes still open after stitching are filled (CGAL triangulate_refine_and_fair_hole) when their
  // border has at most this share of the mesh's edges: scans and CAD exports leave holes of a few
  // dozen edges, a box with a missing side has 4 of 16 (25 %). 0 fills none.
  double max_hole_fraction = 0.3;
  // And, if > 0, at most this many edges (a cap in edges for very large meshes, where the share
  // alone would let a hole the size of a missing side be filled).
  int max_hole_edges = 0;
  void Check() const;
};

struct MeshRepairReport {
  int merged_vertices = 0;             // vertices removed by merging duplicates
  int removed_degenerate_faces = 0;    // repeated vertex or zero area
  int removed_duplicate_faces = 0;     // the same three vertices as an earlier face
  int split_nonmanifold_vertices = 0;  // points CGAL duplicated to make the soup orientable
  int boundary_edges_before = 0;       // after merging, before stitching
  int stitched_boundary_edges = 0;     // border edges closed by stitching
  int holes_filled = 0;                // border cycles closed by hole filling
  int holes_left = 0;                  // border cycles over max_hole_fraction or max_hole_edges
  int holes_not_faired = 0;            // filled, but CGAL's fairing failed (flat patch kept)
  double hole_area_added = 0.0;        // m² of the patches
  bool reversed_orientation = false;   // some or all faces were flipped to face outwards
  bool self_intersecting = false;      // closed, but faces cross (e.g. overlapping shells)
  MeshTopology topology;               // of the result
  std::string Summary() const;
};

// Merges duplicate vertices, drops degenerate and duplicate faces, orients the faces consistently
// (CGAL orient_polygon_soup), stitches borders (stitch_borders), fills the holes left up to
// `max_hole_fraction` and `max_hole_edges` (a patch takes the part label of the faces around its
// hole) and, when the result is closed, orients it to bound a volume with outward normals
// (orient_to_bound_a_volume). Part labels follow their faces. The result may still be open or
// non-manifold: check report->topology.IsWatertight().
TriangleMesh RepairMesh(const TriangleMesh& input,
                        const MeshRepairOptions& options,
                        MeshRepairReport* report);

}  // namespace gf
