// The mass properties of an object whose parts have different densities (a hammer's steel head
// and wooden handle), for the simulator.
//
// The divergence theorem (ComputeMassProperties) needs a closed surface per density, but a part's
// faces are only the part's share of the object's surface. So the solid is integrated on a grid:
// each cell centre inside the mesh (MeshQuery::Contains) gets the density of the part of the face
// nearest to it. The grid is fixed by the mesh's bounding box and the cell size, and the sums run
// in a fixed order, so the result depends on neither the thread count nor the run.
#pragma once

#include "core/mesh.h"

#include <vector>

namespace gf {

class MeshQuery;

// query.mesh() must carry part labels and `part_density` one positive density per part name (any
// unit: only the ratios count). Returns the mesh's exact properties (volume, area, bounding box)
// with the centre of mass as `centroid` and an `inertia_unit_density` such that, as for a uniform
// object, inertia_unit_density · (mass / volume) is the inertia about the centre of mass of the
// object of total `mass`. Cells of `cell` metres, halved until at least 4,000 lie inside (thin
// objects). Throws std::invalid_argument for a mesh without labels or a wrong density list.
MassProperties PartMassProperties(const MeshQuery& query,
                                  const std::vector<double>& part_density,
                                  double cell = 0.002,
                                  int threads = 1);

}  // namespace gf
