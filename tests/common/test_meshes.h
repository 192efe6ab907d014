// Small meshes built in code for tests.
#pragma once

#include "core/mesh.h"

namespace gf::testing {

// Axis-aligned closed box with outward faces (12 triangles), unlabelled.
inline TriangleMesh MakeBox(const Eigen::Vector3d& size,
                            const Eigen::Vector3d& center = Eigen::Vector3d::Zero()) {
  TriangleMesh mesh;
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3d sign((i & 1) ? 0.5 : -0.5, (i & 2) ? 0.5 : -0.5, (i & 4) ? 0.5 : -0.5);
    mesh.vertices.push_back(center + size.cwiseProduct(sign));
  }
  // Corner i has bits (x, y, z); each quad is listed counter-clockwise seen from outside.
  const int quads[6][4] = {
      {0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : quads) {
    mesh.faces.emplace_back(q[0], q[1], q[2]);
    mesh.faces.emplace_back(q[0], q[2], q[3]);
  }
  return mesh;
}

}  // namespace gf::testing
