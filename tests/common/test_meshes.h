// Small meshes built in code for tests.
#pragma once

#include "core/mesh.h"

#include <string>
#include <vector>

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

// A closed square bar along x from −length/2 to length/2, cut into `segments` slices so that
// every face lies on one side of x = split_x: faces there and beyond are part 1 (`names[1]`), the
// others part 0.
inline TriangleMesh MakeLabelledBar(double length,
                                    double side,
                                    int segments,
                                    double split_x,
                                    const std::vector<std::string>& names) {
  TriangleMesh mesh;
  mesh.part_names = names;
  const double h = 0.5 * side;
  const double corner[4][2] = {{-h, -h}, {h, -h}, {h, h}, {-h, h}};  // (y, z), counter-clockwise
  for (int i = 0; i <= segments; ++i) {
    const double x = -0.5 * length + length * i / segments;
    for (const auto& c : corner) mesh.vertices.emplace_back(x, c[0], c[1]);
  }
  const auto part_at = [&](double x) { return x >= split_x ? 1 : 0; };
  for (int i = 0; i < segments; ++i) {
    const double mid = -0.5 * length + length * (i + 0.5) / segments;
    for (int k = 0; k < 4; ++k) {
      const int a = 4 * i + k, b = 4 * i + (k + 1) % 4;
      mesh.faces.emplace_back(a, b, b + 4);
      mesh.faces.emplace_back(a, b + 4, a + 4);
      mesh.face_parts.push_back(part_at(mid));
      mesh.face_parts.push_back(part_at(mid));
    }
  }
  const int last = 4 * segments;
  mesh.faces.emplace_back(0, 2, 1);  // the −x cap, seen from −x
  mesh.faces.emplace_back(0, 3, 2);
  mesh.faces.emplace_back(last, last + 1, last + 2);  // the +x cap
  mesh.faces.emplace_back(last, last + 2, last + 3);
  for (int k = 0; k < 2; ++k) mesh.face_parts.push_back(part_at(-0.5 * length));
  for (int k = 0; k < 2; ++k) mesh.face_parts.push_back(part_at(0.5 * length));
  return mesh;
}

}  // namespace gf::testing
