#include "core/part_mass.h"

#include "core/mesh_query.h"
#include "core/parallel.h"

#include <Eigen/Dense>

#include <cmath>
#include <stdexcept>
#include <string>

namespace gf {
namespace {

// Density-weighted sums over the inside cells of one z slice.
struct Moments {
  double mass = 0.0;
  Eigen::Vector3d first = Eigen::Vector3d::Zero();   // Σ w·x
  Eigen::Matrix3d second = Eigen::Matrix3d::Zero();  // Σ w·x·xᵀ
  int cells = 0;
};

Moments Integrate(const MeshQuery& query,
                  const std::vector<double>& part_density,
                  double cell,
                  int threads) {
  const MassProperties& props = query.properties();
  const Eigen::Vector3d extent = props.Extent();
  Eigen::Vector3i count;
  Eigen::Vector3d origin;  // the first cell's centre; the grid is centred on the bounding box
  for (int k = 0; k < 3; ++k) {
    count[k] = std::max(1, static_cast<int>(std::ceil(extent[k] / cell)));
    origin[k] = props.bbox_min[k] + 0.5 * (extent[k] - count[k] * cell) + 0.5 * cell;
  }
  const TriangleMesh& mesh = query.mesh();
  std::vector<Moments> slices(static_cast<size_t>(count.z()));
  ParallelFor(slices.size(), threads, [&](size_t z, int) {
    Moments& m = slices[z];
    for (int y = 0; y < count.y(); ++y) {
      for (int x = 0; x < count.x(); ++x) {
        const Eigen::Vector3d p = origin + cell * Eigen::Vector3d(x, y, double(z));
        if (!query.Contains(p)) continue;
        const int face = query.Nearest(p).second;
        const double w = part_density[static_cast<size_t>(mesh.face_parts[size_t(face)])];
        m.mass += w;
        m.first += w * p;
        m.second += w * p * p.transpose();
        ++m.cells;
      }
    }
  });
  Moments total;
  for (const Moments& m : slices) {  // in slice order, whatever the threads
    total.mass += m.mass;
    total.first += m.first;
    total.second += m.second;
    total.cells += m.cells;
  }
  return total;
}

}  // namespace

MassProperties PartMassProperties(const MeshQuery& query,
                                  const std::vector<double>& part_density,
                                  double cell,
                                  int threads) {
  const TriangleMesh& mesh = query.mesh();
  if (!mesh.HasParts()) {
    throw std::invalid_argument("PartMassProperties: the mesh has no part labels");
  }
  if (part_density.size() != mesh.part_names.size()) {
    throw std::invalid_argument("PartMassProperties: " + std::to_string(part_density.size()) +
                                " densities for " + std::to_string(mesh.part_names.size()) +
                                " parts");
  }
  for (double d : part_density) {
    if (!(d > 0.0 && std::isfinite(d))) {
      throw std::invalid_argument("PartMassProperties: densities must be positive");
    }
  }
  if (!(cell > 0.0)) throw std::invalid_argument("PartMassProperties: cell must be positive");
  constexpr int kMinCells = 4000;
  Moments m = Integrate(query, part_density, cell, threads);
  while (m.cells < kMinCells && cell > 1e-4) {
    cell *= 0.5;
    m = Integrate(query, part_density, cell, threads);
  }
  if (m.cells == 0) {
    throw std::invalid_argument("PartMassProperties: no grid cell lies inside the mesh");
  }
  MassProperties out = query.properties();
  const Eigen::Vector3d com = m.first / m.mass;
  // Per unit mass: the cell centres' spread about the centre of mass, plus each cell's own
  // inertia (a cube of side h: h²/6 about every axis).
  const Eigen::Matrix3d spread = m.second / m.mass - com * com.transpose();
  const Eigen::Matrix3d per_kg = spread.trace() * Eigen::Matrix3d::Identity() - spread +
                                 (cell * cell / 6.0) * Eigen::Matrix3d::Identity();
  out.centroid = com;
  out.inertia_unit_density = per_kg * out.volume;
  return out;
}

}  // namespace gf
