// A separable synthetic grasp problem for the train tests: box-shaped clouds; positives put the
// gripper's pad centre at the object, negatives hold it 12–20 cm away.
#pragma once

#include "core/rng.h"
#include "core/transform.h"
#include "train/network_options.h"
#include "train/training_data.h"

#include <Eigen/Geometry>

#include <string>
#include <vector>

namespace gf::testing {

// `count` points uniformly on the surface of a box with half-sides `half`, centred at `center`.
inline std::vector<Eigen::Vector3f> BoxCloud(const Eigen::Vector3d& half,
                                             const Eigen::Vector3d& center,
                                             int count,
                                             Rng& rng) {
  const double areas[3] = {half.y() * half.z(), half.x() * half.z(), half.x() * half.y()};
  const double total = areas[0] + areas[1] + areas[2];
  std::vector<Eigen::Vector3f> points;
  for (int i = 0; i < count; ++i) {
    const double pick = rng.Uniform(0, total);
    const int axis = pick < areas[0] ? 0 : pick < areas[0] + areas[1] ? 1 : 2;
    Eigen::Vector3d p;
    for (int k = 0; k < 3; ++k) p[k] = rng.Uniform(-half[k], half[k]);
    p[axis] = rng.Bernoulli(0.5) ? half[axis] : -half[axis];
    points.push_back((p + center).cast<float>());
  }
  return points;
}

// A grasp whose pad centre (z = 0.1034 in the grasp frame) is at `target`, random orientation.
inline Eigen::Matrix4d GraspAt(const Eigen::Vector3d& target, Rng& rng) {
  const Eigen::Matrix3d R = rng.UniformRotation().toRotationMatrix();
  return MakeTransform(R, target - R * Eigen::Vector3d(0, 0, 0.1034));
}

inline TrainingObject SyntheticObject(const std::string& id,
                                      const std::string& role,
                                      int grasps_per_label,
                                      int cloud_points,
                                      uint64_t seed) {
  Rng rng(seed, HashString(id));
  TrainingObject o;
  o.id = id;
  o.category = "box";
  o.role = role;
  const Eigen::Vector3d half(
      rng.Uniform(0.02, 0.04), rng.Uniform(0.02, 0.04), rng.Uniform(0.02, 0.05));
  const Eigen::Vector3d center(rng.Uniform(-0.05, 0.05), rng.Uniform(-0.05, 0.05), 0.0);
  for (int c = 0; c < 3; ++c) o.clouds.push_back(BoxCloud(half, center, cloud_points, rng));
  for (int i = 0; i < 2 * grasps_per_label; ++i) {
    const bool positive = i % 2 == 0;
    Eigen::Vector3d target = center;
    if (!positive) target += rng.UnitVector() * rng.Uniform(0.12, 0.2);
    o.T_obj_grasp.push_back(GraspAt(target, rng));
    o.label.push_back(positive ? 1 : 0);
    o.hard.push_back(!positive && i % 4 == 1 ? 1 : 0);
  }
  return o;
}

// Local sets as mined ones: every positive of every object gets `per_parent` children, its pose
// moved by up to 4 cm in a random direction; a child is positive iff it moved less than 2 cm.
inline void AddLocalSets(TrainingData* data, int per_parent, uint64_t seed) {
  Rng rng(seed, 0x4c53);
  for (TrainingObject& o : data->objects) {
    const size_t parents = o.T_obj_grasp.size();
    o.local_set.assign(parents, -1);
    for (size_t p = 0; p < parents; ++p) {
      if (!o.label[p]) continue;
      o.local_set[p] = static_cast<int32_t>(p);
      for (int k = 0; k < per_parent; ++k) {
        const double distance = rng.Uniform(0.0, 0.04);
        Eigen::Matrix4d T = o.T_obj_grasp[p];
        T.topRightCorner<3, 1>() += rng.UnitVector() * distance;
        o.T_obj_grasp.push_back(T);
        o.label.push_back(distance < 0.02 ? 1 : 0);
        o.hard.push_back(distance < 0.02 ? 0 : 1);
        o.local_set.push_back(static_cast<int32_t>(p));
      }
    }
  }
}

inline TrainingData SyntheticData(int train_objects,
                                  int test_objects,
                                  int grasps_per_label,
                                  int points) {
  TrainingData data;
  for (int i = 0; i < train_objects; ++i)
    data.objects.push_back(
        SyntheticObject("train" + std::to_string(i), "train", grasps_per_label, points, 7));
  for (int i = 0; i < test_objects; ++i)
    data.objects.push_back(
        SyntheticObject("test" + std::to_string(i), "test", grasps_per_label, points, 7));
  return data;
}

// The synthetic boxes with every positive turned top-down (approach −z, random yaw), the pad
// centre kept at the box centre.
inline TrainingData TopDownData(int objects, int grasps, int points) {
  TrainingData data = SyntheticData(objects, 1, grasps, points);
  Rng rng(11);
  for (TrainingObject& o : data.objects) {
    for (size_t i = 0; i < o.T_obj_grasp.size(); ++i) {
      if (!o.label[i]) continue;
      const Eigen::Vector3d pad = (o.T_obj_grasp[i] * Eigen::Vector4d(0, 0, 0.1034, 1)).head<3>();
      const Eigen::Matrix3d R =
          (Eigen::AngleAxisd(rng.Uniform(0, 2 * kPi), Eigen::Vector3d::UnitZ()) *
           Eigen::AngleAxisd(kPi, Eigen::Vector3d::UnitX()))
              .toRotationMatrix();
      o.T_obj_grasp[i] = MakeTransform(R, pad - R * Eigen::Vector3d(0, 0, 0.1034));
    }
  }
  return data;
}

// A network small enough for tests (milliseconds per batch).
inline NetworkOptions TinyNetwork() {
  NetworkOptions o;
  o.cloud_points = 64;
  o.sa1_centroids = 16;
  o.sa1_radius = 0.05;
  o.sa1_samples = 16;
  o.sa1_mlp = "16,16,32";
  o.sa2_centroids = 8;
  o.sa2_radius = 0.1;
  o.sa2_samples = 8;
  o.sa2_mlp = "32,32,64";
  o.sa3_mlp = "64,64";
  o.fc = 32;
  o.head_mlp = "16";
  o.pose_hidden = 16;
  return o;
}

}  // namespace gf::testing
