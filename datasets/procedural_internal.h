// Internal to the procedural generator: the per-category builders shared by procedural.cc,
// procedural_upright.cc and procedural_flat.cc. Not part of the public API.
#pragma once

#include "core/mesh.h"
#include "core/rng.h"
#include "datasets/procedural.h"

#include <string>
#include <utility>
#include <vector>

namespace gf {
namespace procedural_internal {

// Draws shape parameters from the object's Rng and records each one (name, value) in draw order, so
// ProceduralObject::parameters documents exactly what was drawn. Ranges may depend on earlier
// draws.
class ParameterSampler {
 public:
  ParameterSampler(Rng* rng, std::vector<std::pair<std::string, double>>* parameters)
      : rng_(rng), parameters_(parameters) {}

  // Uniform in [lo, hi).
  double Uniform(const std::string& name, double lo, double hi) {
    return Record(name, rng_->Uniform(lo, hi));
  }
  // Uniform integer in [lo, hi].
  int UniformInt(const std::string& name, int lo, int hi) {
    return static_cast<int>(Record(name, static_cast<double>(rng_->UniformInt(lo, hi))));
  }
  // Recorded as 1 or 0.
  bool Bernoulli(const std::string& name, double p) {
    return Record(name, rng_->Bernoulli(p) ? 1.0 : 0.0) != 0.0;
  }

 private:
  double Record(const std::string& name, double value) {
    parameters_->emplace_back(name, value);
    return value;
  }

  Rng* rng_;
  std::vector<std::pair<std::string, double>>* parameters_;
};

// Each builder draws its parameters and returns the labelled mesh in a convenient build frame; the
// caller moves it onto the ground and checks it. Part names must match CategoryPartNames().
// Upright, revolved bodies (procedural_upright.cc):
TriangleMesh BuildMug(const ProceduralObjectOptions& options, ParameterSampler* draw);
TriangleMesh BuildBottle(const ProceduralObjectOptions& options, ParameterSampler* draw);
TriangleMesh BuildCylinder(const ProceduralObjectOptions& options, ParameterSampler* draw);
TriangleMesh BuildPan(const ProceduralObjectOptions& options, ParameterSampler* draw);
TriangleMesh BuildBowl(const ProceduralObjectOptions& options, ParameterSampler* draw);
// Boxes and objects lying flat (procedural_flat.cc):
TriangleMesh BuildBoxObject(const ProceduralObjectOptions& options, ParameterSampler* draw);
TriangleMesh BuildHammer(const ProceduralObjectOptions& options, ParameterSampler* draw);
TriangleMesh BuildScissors(const ProceduralObjectOptions& options, ParameterSampler* draw);
TriangleMesh BuildSpatula(const ProceduralObjectOptions& options, ParameterSampler* draw);
TriangleMesh BuildFork(const ProceduralObjectOptions& options, ParameterSampler* draw);
// Random unions of primitives (procedural_composite.cc):
TriangleMesh BuildComposite(const ProceduralObjectOptions& options, ParameterSampler* draw);

}  // namespace procedural_internal
}  // namespace gf
