// Triangle meshes with per-face part labels, and their mass properties.
//
// Every object in the toolchain is a TriangleMesh in metres, in the object frame. Part labels
// ("handle", "body", ...) travel with the faces so later stages (observations, the handover
// classifier, evaluation) can tell which part a point or a grasp touches.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <string>
#include <vector>

namespace gf {

struct TriangleMesh {
  std::vector<Eigen::Vector3d> vertices;
  // Vertex indices, counter-clockwise seen from outside (outward normals).
  std::vector<Eigen::Vector3i> faces;
  // Either empty (no labels) or one entry per face: an index into part_names.
  std::vector<int> face_parts;
  std::vector<std::string> part_names;

  size_t NumVertices() const { return vertices.size(); }
  size_t NumFaces() const { return faces.size(); }
  bool HasParts() const { return !face_parts.empty(); }

  // Index of a part name, or -1.
  int PartIndex(const std::string& name) const;
  // Index of a part name, appending it to part_names when it is new.
  int AddPart(const std::string& name);
};

// Appends `src` to `dst`, remapping vertex indices and part names. When `src` has no labels its
// faces get the part `default_part` (added to dst's names) — pass "" to leave them unlabelled,
// which is only allowed while dst has no labels either.
void AppendMesh(const TriangleMesh& src, const std::string& default_part, TriangleMesh* dst);

// Applies a rigid transform (or any affine one with positive determinant) to all vertices.
void TransformMesh(const Eigen::Affine3d& T_new_old, TriangleMesh* mesh);

struct MeshTopology {
  int boundary_edges = 0;     // undirected edges used by exactly one face
  int nonmanifold_edges = 0;  // undirected edges used by three or more faces
  int misoriented_edges = 0;  // edges whose two faces traverse them in the same direction
  int degenerate_faces = 0;   // faces with a repeated vertex index or zero area
  // Closed, 2-manifold and consistently oriented: every edge has exactly two faces that use it in
  // opposite directions, and no face is degenerate.
  bool IsWatertight() const {
    return boundary_edges == 0 && nonmanifold_edges == 0 && misoriented_edges == 0 &&
           degenerate_faces == 0;
  }
};

MeshTopology ComputeTopology(const TriangleMesh& mesh);

struct MassProperties {
  double surface_area = 0.0;  // m²
  // Signed volume (m³) from the divergence theorem; positive for a closed mesh with outward
  // normals.
  double volume = 0.0;
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();  // centre of volume, object frame
  // Inertia tensor about the centroid for unit density (kg·m² per kg/m³); multiply by density.
  Eigen::Matrix3d inertia_unit_density = Eigen::Matrix3d::Zero();
  Eigen::Vector3d bbox_min = Eigen::Vector3d::Zero();
  Eigen::Vector3d bbox_max = Eigen::Vector3d::Zero();

  Eigen::Vector3d Extent() const { return bbox_max - bbox_min; }
};

// Volume integrals are only meaningful for watertight meshes; the caller checks the topology.
MassProperties ComputeMassProperties(const TriangleMesh& mesh);

// Face normal (unit length) and area; a zero vector and 0 for a degenerate face.
Eigen::Vector3d FaceNormal(const TriangleMesh& mesh, int face);
double FaceArea(const TriangleMesh& mesh, int face);

}  // namespace gf
