#include "core/mesh.h"

#include <algorithm>
#include <cstdint>
#include <stdexcept>
#include <unordered_map>

namespace gf {

int TriangleMesh::PartIndex(const std::string& name) const {
  const auto it = std::find(part_names.begin(), part_names.end(), name);
  return it == part_names.end() ? -1 : static_cast<int>(it - part_names.begin());
}

int TriangleMesh::AddPart(const std::string& name) {
  const int index = PartIndex(name);
  if (index >= 0) return index;
  part_names.push_back(name);
  return static_cast<int>(part_names.size()) - 1;
}

void AppendMesh(const TriangleMesh& src, const std::string& default_part, TriangleMesh* dst) {
  const bool labelled = src.HasParts() || !default_part.empty();
  if (!labelled && dst->HasParts()) {
    throw std::invalid_argument("AppendMesh: appending unlabelled faces to a labelled mesh");
  }
  if (labelled && !dst->HasParts() && !dst->faces.empty()) {
    throw std::invalid_argument("AppendMesh: appending labelled faces to an unlabelled mesh");
  }
  const int offset = static_cast<int>(dst->vertices.size());
  dst->vertices.insert(dst->vertices.end(), src.vertices.begin(), src.vertices.end());
  for (const Eigen::Vector3i& f : src.faces) dst->faces.push_back(f.array() + offset);
  if (!labelled) return;
  if (src.HasParts()) {
    std::vector<int> remap(src.part_names.size());
    for (size_t i = 0; i < remap.size(); ++i) remap[i] = dst->AddPart(src.part_names[i]);
    for (int p : src.face_parts) dst->face_parts.push_back(remap.at(p));
  } else {
    const int part = dst->AddPart(default_part);
    dst->face_parts.insert(dst->face_parts.end(), src.faces.size(), part);
  }
}

void TransformMesh(const Eigen::Affine3d& T_new_old, TriangleMesh* mesh) {
  if (T_new_old.linear().determinant() <= 0.0) {
    throw std::invalid_argument("TransformMesh: transform must preserve orientation");
  }
  for (Eigen::Vector3d& v : mesh->vertices) v = T_new_old * v;
}

Eigen::Vector3d FaceNormal(const TriangleMesh& mesh, int face) {
  const Eigen::Vector3i& f = mesh.faces[face];
  const Eigen::Vector3d n =
      (mesh.vertices[f[1]] - mesh.vertices[f[0]]).cross(mesh.vertices[f[2]] - mesh.vertices[f[0]]);
  const double norm = n.norm();
  return norm > 0.0 ? Eigen::Vector3d(n / norm) : Eigen::Vector3d::Zero();
}

double FaceArea(const TriangleMesh& mesh, int face) {
  const Eigen::Vector3i& f = mesh.faces[face];
  return 0.5 * (mesh.vertices[f[1]] - mesh.vertices[f[0]])
                   .cross(mesh.vertices[f[2]] - mesh.vertices[f[0]])
                   .norm();
}

MeshTopology ComputeTopology(const TriangleMesh& mesh) {
  MeshTopology topology;
  // Directed edge counts keyed by (from, to); an undirected edge is the pair of both directions.
  std::unordered_map<uint64_t, int> directed;
  directed.reserve(mesh.faces.size() * 3);
  const auto key = [](int a, int b) {
    return (static_cast<uint64_t>(static_cast<uint32_t>(a)) << 32) | static_cast<uint32_t>(b);
  };
  for (size_t i = 0; i < mesh.faces.size(); ++i) {
    const Eigen::Vector3i& f = mesh.faces[i];
    if (f[0] == f[1] || f[1] == f[2] || f[0] == f[2] ||
        FaceArea(mesh, static_cast<int>(i)) <= 0.0) {
      ++topology.degenerate_faces;
      continue;
    }
    for (int k = 0; k < 3; ++k) ++directed[key(f[k], f[(k + 1) % 3])];
  }
  for (const auto& [edge, count] : directed) {
    const int a = static_cast<int>(edge >> 32);
    const int b = static_cast<int>(edge & 0xffffffffu);
    const auto reverse = directed.find(key(b, a));
    const int reverse_count = reverse == directed.end() ? 0 : reverse->second;
    // Visit every undirected edge once: from its smaller end, or from the only direction present.
    if (reverse_count > 0 && a > b) continue;
    const int total = count + reverse_count;
    if (total == 1) {
      ++topology.boundary_edges;
    } else if (total > 2) {
      ++topology.nonmanifold_edges;
    } else if (count != 1 || reverse_count != 1) {
      ++topology.misoriented_edges;
    }
  }
  return topology;
}

MassProperties ComputeMassProperties(const TriangleMesh& mesh) {
  MassProperties props;
  if (mesh.vertices.empty()) return props;
  props.bbox_min = props.bbox_max = mesh.vertices.front();
  for (const Eigen::Vector3d& v : mesh.vertices) {
    props.bbox_min = props.bbox_min.cwiseMin(v);
    props.bbox_max = props.bbox_max.cwiseMax(v);
  }
  // Sum over tetrahedra (origin, a, b, c). Taking the bounding-box centre as the origin keeps the
  // numbers well conditioned for objects far from the frame origin.
  const Eigen::Vector3d origin = 0.5 * (props.bbox_min + props.bbox_max);
  double volume = 0.0;
  Eigen::Vector3d first_moment = Eigen::Vector3d::Zero();
  Eigen::Matrix3d second_moment = Eigen::Matrix3d::Zero();  // ∫ x xᵀ dV about `origin`
  for (size_t i = 0; i < mesh.faces.size(); ++i) {
    const Eigen::Vector3i& f = mesh.faces[i];
    const Eigen::Vector3d a = mesh.vertices[f[0]] - origin;
    const Eigen::Vector3d b = mesh.vertices[f[1]] - origin;
    const Eigen::Vector3d c = mesh.vertices[f[2]] - origin;
    props.surface_area += 0.5 * (b - a).cross(c - a).norm();
    const double v = a.dot(b.cross(c)) / 6.0;
    volume += v;
    const Eigen::Vector3d sum = a + b + c;
    first_moment += v * sum / 4.0;
    second_moment += (v / 20.0) * (a * a.transpose() + b * b.transpose() + c * c.transpose() +
                                   sum * sum.transpose());
  }
  props.volume = volume;
  if (volume == 0.0) return props;
  const Eigen::Vector3d centroid_local = first_moment / volume;
  props.centroid = centroid_local + origin;
  const Eigen::Matrix3d central =
      second_moment - volume * centroid_local * centroid_local.transpose();
  props.inertia_unit_density = central.trace() * Eigen::Matrix3d::Identity() - central;
  return props;
}

}  // namespace gf
