// Counter-keyed random numbers.
//
// Every random draw in the toolchain comes from an Rng keyed by (seed, stream, index) — for example
// (run seed, object id, grasp index) — so results never depend on thread count, shard layout or
// restarts. The generator and the distributions are our own (xoshiro256** seeded by SplitMix64,
// Box–Muller normals) because std:: distributions differ between standard libraries, and files must
// be byte-identical for the same seed everywhere. (Normal, UnitVector and UniformRotation call
// libm's log/sin/cos, whose last bit may differ between C libraries; Uniform and UniformInt do
// not.)
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstdint>
#include <string_view>

namespace gf {

// 64-bit FNV-1a of a string: turns an object id into a stream key.
uint64_t HashString(std::string_view text);
// FNV-1a of a pose's 16 doubles (their bits): keys the draws made for one grasp, so a grasp gets
// the same draws wherever it appears in a list.
uint64_t HashPose(const Eigen::Matrix4d& pose);

class Rng {
 public:
  // A generator for item `index` of stream `stream` under run seed `seed`.
  explicit Rng(uint64_t seed, uint64_t stream = 0, uint64_t index = 0);

  uint64_t NextU64();
  // Uniform in [0, 1).
  double Uniform();
  // Uniform in [lo, hi).
  double Uniform(double lo, double hi);
  // Uniform integer in [lo, hi] (inclusive).
  int64_t UniformInt(int64_t lo, int64_t hi);
  // Standard normal.
  double Normal();
  double Normal(double mean, double stddev) { return mean + stddev * Normal(); }
  bool Bernoulli(double p) { return Uniform() < p; }
  // Uniform on the unit sphere.
  Eigen::Vector3d UnitVector();
  // Uniform over SO(3) (Shoemake's method).
  Eigen::Quaterniond UniformRotation();

 private:
  uint64_t state_[4];
};

}  // namespace gf
