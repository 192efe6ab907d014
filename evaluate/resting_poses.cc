#include "evaluate/resting_poses.h"

#include <Eigen/Geometry>
#include <LinearMath/btConvexHullComputer.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace gf {
namespace {

struct HullFace {
  Eigen::Vector3d normal;                // outward, unit
  double offset = 0.0;                   // normal · x on the face
  std::vector<Eigen::Vector3d> corners;  // in order around the face
};

std::vector<HullFace> HullFaces(const TriangleMesh& mesh) {
  std::vector<double> coords;
  coords.reserve(3 * mesh.vertices.size());
  for (const Eigen::Vector3d& v : mesh.vertices)
    coords.insert(coords.end(), v.data(), v.data() + 3);
  btConvexHullComputer computer;
  computer.compute(coords.data(), 3 * sizeof(double), static_cast<int>(mesh.vertices.size()), 0, 0);
  std::vector<HullFace> faces;
  for (int f = 0; f < computer.faces.size(); ++f) {
    HullFace face;
    const btConvexHullComputer::Edge* first = &computer.edges[computer.faces[f]];
    const btConvexHullComputer::Edge* edge = first;
    Eigen::Vector3d newell = Eigen::Vector3d::Zero();
    do {
      const int source = computer.original_vertex_index[edge->getSourceVertex()];
      const int target = computer.original_vertex_index[edge->getTargetVertex()];
      face.corners.push_back(mesh.vertices[source]);
      newell += mesh.vertices[source].cross(mesh.vertices[target]);
      edge = edge->getNextEdgeOfFace();
    } while (edge != first && face.corners.size() < 100000);
    if (newell.norm() < 1e-12) continue;
    face.normal = newell.normalized();
    face.offset = face.normal.dot(face.corners[0]);
    faces.push_back(face);
  }
  return faces;
}

// Is `point` (on the face's plane) inside the convex face, at least `margin` from its edges?
bool InsideFace(const HullFace& face, const Eigen::Vector3d& point, double margin) {
  const size_t n = face.corners.size();
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d& a = face.corners[i];
    const Eigen::Vector3d& b = face.corners[(i + 1) % n];
    const Eigen::Vector3d inward = face.normal.cross(b - a).normalized();
    if (inward.dot(point - a) < margin) return false;
  }
  return true;
}

}  // namespace

Eigen::Vector3d VolumeCentroid(const TriangleMesh& mesh) {
  double volume = 0.0;
  Eigen::Vector3d moment = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3i& f : mesh.faces) {
    const Eigen::Vector3d& a = mesh.vertices[f[0]];
    const Eigen::Vector3d& b = mesh.vertices[f[1]];
    const Eigen::Vector3d& c = mesh.vertices[f[2]];
    const double v = a.dot(b.cross(c)) / 6.0;  // the tetrahedron with the origin
    volume += v;
    moment += v * (a + b + c) / 4.0;
  }
  if (!(std::abs(volume) > 1e-12)) throw std::invalid_argument("mesh: no enclosed volume");
  return moment / volume;
}

std::vector<RestingPose> StableRestingPoses(const TriangleMesh& mesh, double min_probability) {
  const Eigen::Vector3d com = VolumeCentroid(mesh);
  const std::vector<HullFace> faces = HullFaces(mesh);
  if (faces.size() < 4) throw std::invalid_argument("mesh: its convex hull is flat");

  // Directions from the centre of mass on a Fibonacci sphere: each lands on the face its ray
  // leaves the hull through.
  constexpr int kDirections = 4096;
  std::vector<int> hits(faces.size(), 0);
  const double golden = 3.14159265358979323846 * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < kDirections; ++i) {
    const double z = 1.0 - (2.0 * i + 1.0) / kDirections;
    const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
    const Eigen::Vector3d u(r * std::cos(golden * i), r * std::sin(golden * i), z);
    int best = -1;
    double best_t = std::numeric_limits<double>::infinity();
    for (size_t f = 0; f < faces.size(); ++f) {
      const double along = faces[f].normal.dot(u);
      if (along <= 1e-12) continue;
      const double t = (faces[f].offset - faces[f].normal.dot(com)) / along;
      if (t < best_t) best_t = t, best = static_cast<int>(f);
    }
    if (best >= 0) ++hits[best];
  }

  std::vector<RestingPose> poses;
  double total = 0.0;
  for (size_t f = 0; f < faces.size(); ++f) {
    const double share = static_cast<double>(hits[f]) / kDirections;
    const Eigen::Vector3d foot =
        com - (faces[f].normal.dot(com) - faces[f].offset) * faces[f].normal;
    if (share < min_probability || !InsideFace(faces[f], foot, 1e-4)) continue;
    RestingPose pose;
    pose.normal_obj = faces[f].normal;
    pose.R_rest_obj = Eigen::Quaterniond::FromTwoVectors(faces[f].normal, -Eigen::Vector3d::UnitZ())
                          .toRotationMatrix();
    pose.probability = share;
    total += share;
    poses.push_back(pose);
  }
  for (RestingPose& p : poses) p.probability /= total;
  std::stable_sort(poses.begin(), poses.end(), [](const RestingPose& a, const RestingPose& b) {
    return a.probability > b.probability;
  });
  return poses;
}

}  // namespace gf
