// The object-set manifest: the list of objects every later stage reads.
//
// objects/manifest.json holds, per object: id, category, source, mesh file (relative to the
// manifest), scale applied at import, mass, friction, part names, train/test split and the mesh's
// measured properties. Format field by field in docs/formats.md.
#pragma once

#include <Eigen/Core>

#include <string>
#include <vector>

namespace gf {

struct ObjectRecord {
  std::string id;        // unique, file-name safe: [a-z0-9_-]
  std::string category;  // "mug", ... or a user's label
  std::string source;    // "procedural:mug:seed=12" or "import:<original file>"
  std::string mesh;      // path relative to the manifest's folder
  double scale = 1.0;    // applied to the source coordinates to get metres
  double mass = 0.2;     // kg
  double friction = 1.0;
  std::vector<std::string> parts;
  // Relative density of each part (aligned with `parts`; any unit, only the ratios count: the
  // total stays `mass`), for objects whose parts are of different materials (a hammer's steel head
  // and wooden handle); empty: uniform density. The simulator takes the centre of mass and the
  // inertia from them (core/part_mass.h).
  std::vector<double> part_densities;
  std::string split;  // "train" or "test"; "" until AssignSplits decides
  // Measured on the stored mesh.
  double volume = 0.0;                               // m³
  Eigen::Vector3d extent = Eigen::Vector3d::Zero();  // bounding-box sides, m
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  bool watertight = false;
};

struct ObjectManifest {
  std::vector<ObjectRecord> objects;

  const ObjectRecord* Find(const std::string& id) const;
  // Inserts or replaces by id, keeping the list sorted by id (stable files for any input order).
  void Upsert(const ObjectRecord& record);
};

constexpr int kManifestVersion = 1;

// Throws InputError naming the file and the field.
ObjectManifest ReadManifest(const std::string& path);
// Atomic write.
void WriteManifest(const std::string& path, const ObjectManifest& manifest);

// Ids are file names: lower-case letters, digits, '_' and '-'. Turns any name into one.
std::string SanitizeObjectId(const std::string& name);
bool IsValidObjectId(const std::string& id);

// Deterministic train/test split by object for the records whose split is still "". Within each
// category the target is round(test_fraction · n) test objects (at least one when n ≥ 2 and
// test_fraction > 0); objects already assigned keep their split (adding objects later never moves
// an object between train and test), and the new ones are taken in the order of a hash of (seed,
// id), so the result does not depend on the order objects were added.
void AssignSplits(double test_fraction, uint64_t seed, ObjectManifest* manifest);

// The validation objects: per category the first `per_category` train objects by a hash of the
// id, always leaving one of the category to train on. gf-train --eval_split validation holds them
// out; gf-refine and gf-evaluate --split validation select them (per_category 1), so settings can
// be chosen on objects no training saw without looking at the test split.
std::vector<std::string> ValidationObjectIds(const ObjectManifest& manifest, int per_category);

}  // namespace gf
