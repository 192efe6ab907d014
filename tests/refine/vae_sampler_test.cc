// --sampler vae: grasps decoded from a trained VAE pass the scene's rules, deterministic per seed
// (built only with the train stage).
#include "core/errors.h"
#include "core/gripper.h"
#include "core/options.h"
#include "core/rng.h"
#include "core/transform.h"
#include "refine/samplers.h"
#include "train/synthetic_data.h"
#include "train/vae_trainer.h"

#include "common/temp_dir.h"
#include <Eigen/Geometry>
#include <gtest/gtest.h>

namespace gf {
namespace {

const GripperModel& Panda() {
  static const GripperModel gripper = LoadGripper(ResolveGripperPath("franka_panda"));
  return gripper;
}

// A VAE trained for a few epochs on top-down grasps of the synthetic boxes.
const std::string& TinyVaeModel() {
  static const std::string dir = [] {
    const std::string d = FreshTempDir("refine_vae");
    TrainOptions o;
    o.model = "vae";
    o.output_dir = d;
    o.network = testing::TinyNetwork();
    o.threads = 1;
    o.epochs = 15;
    o.lr = 3e-3;
    o.batch_size = 4;
    o.micro_batch = 4;
    o.vae.grasps_per_cloud = 8;
    o.augmentation.enabled = false;
    o.vae.eval_samples = 10;
    o.progress = false;
    TrainVae(testing::TopDownData(4, 32, 64), o, Panda());
    return d;
  }();
  return dir;
}

TEST(SampleGrasps, VaeSamplesPassTheTableRuleAndRepeatPerSeed) {
  const TrainingData data = testing::SyntheticData(1, 0, 4, 256);
  const std::vector<Eigen::Vector3f>& cloud = data.objects[0].clouds[0];
  float bottom = cloud[0].z();
  for (const auto& p : cloud) bottom = std::min(bottom, p.z());
  SamplerScene scene;
  scene.table_obj = TablePlane{Eigen::Vector3d::UnitZ(), -double(bottom)};
  SamplerOptions options;
  options.vae_model = TinyVaeModel();  // "auto" becomes vae
  options.count = 40;
  EXPECT_EQ(options.Resolved(), "vae");
  SamplerCounts counts;
  const std::vector<Eigen::Matrix4d> a =
      SampleGrasps(cloud, Panda(), options, 3, "box_0", scene, &counts);
  ASSERT_EQ(a.size(), 40u) << counts.Summary();
  EXPECT_EQ(counts.kept, 40);
  EXPECT_EQ(
      counts.attempts,
      counts.kept + counts.table + counts.pregrasp_table + counts.unobserved + counts.approach);
  const SceneGraspFilter filter(scene, Panda(), options.scene_rules, cloud);
  for (const Eigen::Matrix4d& T : a) EXPECT_EQ(filter.Check(T), GraspRule::kKept);
  const std::vector<Eigen::Matrix4d> again =
      SampleGrasps(cloud, Panda(), options, 3, "box_0", scene);
  for (size_t i = 0; i < a.size(); ++i) EXPECT_TRUE(a[i].isApprox(again[i], 1e-12)) << i;
  const std::vector<Eigen::Matrix4d> other =
      SampleGrasps(cloud, Panda(), options, 4, "box_0", scene);
  EXPECT_FALSE(a[0].isApprox(other[0], 1e-6));
  // A table above the object forbids every sample: none is returned, every attempt is counted.
  scene.table_obj = TablePlane{Eigen::Vector3d::UnitZ(), -1.0};
  options.vae_attempts_per_grasp = 20;
  SamplerCounts none;
  EXPECT_TRUE(SampleGrasps(cloud, Panda(), options, 3, "box_0", scene, &none).empty());
  EXPECT_EQ(none.attempts, int64_t{options.count} * options.vae_attempts_per_grasp);
  EXPECT_EQ(none.table + none.pregrasp_table, none.attempts);
}

TEST(SampleGrasps, VaeNeedsAVaeModel) {
  SamplerOptions options;
  options.sampler = "vae";
  EXPECT_THROW(options.Check(), OptionError);
  options.vae_model = "/nonexistent/vae";
  const std::vector<Eigen::Vector3f> cloud(10, Eigen::Vector3f(0, 0, 0.05f));
  EXPECT_THROW(SampleGrasps(cloud, Panda(), options, 0, "x"), InputError);
}

}  // namespace
}  // namespace gf
