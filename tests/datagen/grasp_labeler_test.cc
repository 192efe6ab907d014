#include "datagen/grasp_labeler.h"

#include "core/errors.h"
#include "core/manifest.h"
#include "datagen/test_objects.h"
#include "datasets/object_set.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>

namespace gf {
namespace {

// One procedural hammer (steel head, wooden handle) and one mug (uniform).
const std::string& ObjectSet() {
  static const std::string dir = [] {
    const std::string d =
        ::testing::TempDir() + "/grasp_labeler_objects_" + std::to_string(getpid());
    std::filesystem::remove_all(d);
    GenerateObjectsOptions options;
    options.output_dir = d;
    options.categories = {"hammer", "mug"};
    options.objects_per_category = 1;
    options.part_densities = true;
    RunGenerateObjects(options);
    return d;
  }();
  return dir;
}

ObjectRecord Record(const std::string& id) {
  return *ReadManifest(ObjectSet() + "/manifest.json").Find(id);
}

// The simulated body's centre of mass (the grasp files' object/com) follows the part densities.
TEST(ObjectLabeler, PartDensitiesPutTheCentreOfMassInTheHeavyPart) {
  const GripperModel gripper = testing::Panda();
  ObjectLabelerOptions options;
  options.threads = 2;
  const ObjectRecord hammer = Record("hammer_000");
  ASSERT_EQ(hammer.part_densities, (std::vector<double>{7850.0, 700.0}));
  ObjectRecord uniform = hammer;
  uniform.part_densities.clear();
  const ObjectLabeler steel(hammer, ObjectSet(), gripper, options);
  const ObjectLabeler wood(uniform, ObjectSet(), gripper, options);
  const Eigen::Vector3d centroid = wood.query().properties().centroid;
  EXPECT_EQ(wood.Header().object.com, centroid);
  // The head is at the +x end of the hammer (procedural_flat.cc), a third of its volume or less:
  // the steel moves the centre of mass most of the way there.
  const Eigen::Vector3d head_centre = [&] {
    const TriangleMesh& mesh = wood.query().mesh();
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    int n = 0;
    for (size_t f = 0; f < mesh.faces.size(); ++f) {
      if (mesh.face_parts[f] != 0) continue;
      for (int k = 0; k < 3; ++k) sum += mesh.vertices[size_t(mesh.faces[f][k])];
      n += 3;
    }
    return Eigen::Vector3d(sum / n);
  }();
  const Eigen::Vector3d com = steel.Header().object.com;
  EXPECT_LT((com - head_centre).norm(), 0.35 * (centroid - head_centre).norm())
      << com.transpose() << " vs centroid " << centroid.transpose();
  EXPECT_EQ(steel.Header().object.mass, hammer.mass);  // the densities shape, the mass stays
  // The mug has none: its body is the mesh's.
  const ObjectLabeler mug(Record("mug_000"), ObjectSet(), gripper, options);
  EXPECT_TRUE(mug.record().part_densities.empty());
  EXPECT_EQ(mug.Header().object.com, mug.query().properties().centroid);
}

TEST(ObjectLabeler, DensitiesForOtherPartsThanTheMeshsAreRefused) {
  ObjectRecord hammer = Record("hammer_000");
  hammer.parts = {"handle", "head"};  // not the mesh's order
  ObjectLabelerOptions options;
  options.threads = 1;
  try {
    ObjectLabeler labeler(hammer, ObjectSet(), testing::Panda(), options);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("part_densities"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace gf
