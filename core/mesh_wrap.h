// Alpha wrapping (CGAL 3D Alpha Wrapping): a watertight, orientable 2-manifold around any input —
// triangle soups, self-intersections, overlapping shells, inner faces — that the repair of
// core/mesh_repair.h cannot close. The wrap is an offset surface: it keeps features larger than α
// and lies about `offset` outside the input.
#pragma once

#include "core/mesh.h"

#include <string>

namespace gf {

struct MeshWrapOptions {
  // α and the offset relative to the mesh's largest side: 0.02 and 0.005 keep features of ~2 mm
  // on a 10 cm object and put the wrap 0.5 mm outside it.
  double alpha_fraction = 0.02;
  double offset_fraction = 0.005;
  // The wrap is refused when its Hausdorff distance from the input exceeds this share of the
  // largest side. A wrap's faces span gaps narrower than α, so they lie up to about α + offset from
  // the input (2.4–2.9 mm on assimp's test models at α = 2.4 mm, offset 0.6 mm): a limit below
  // α + offset refuses good wraps.
  double max_deviation_fraction = 0.04;
  void Check() const;
};

struct MeshWrapReport {
  double alpha = 0.0;          // m
  double offset = 0.0;         // m
  double deviation = 0.0;      // m: Hausdorff distance, wrap to input (checked)
  double input_to_wrap = 0.0;  // m: input to wrap (reported; large with inner faces)
  int faces = 0;
  bool accepted = false;  // watertight and within max_deviation_fraction
  std::string Summary() const;
};

// The alpha wrap of `input`. Part labels: each face of the wrap takes the label of the input face
// nearest to its centroid. Distances: CGAL's approximate one-sided Hausdorff distances (seeded
// grid samples on one surface, α/2 apart, measured to the other).
TriangleMesh WrapMesh(const TriangleMesh& input,
                      const MeshWrapOptions& options,
                      MeshWrapReport* report);

}  // namespace gf
