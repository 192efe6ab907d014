#include "refine/scene.h"

#include "core/errors.h"

#include "common/mutations.h"
#include <gtest/gtest.h>

namespace gf {
namespace {

TEST(LoadScene, ReadsTheShippedScene) {
  const Scene scene = LoadScene(ResolveScenePath("panda_table"));
  EXPECT_TRUE(scene.T_world_base.allFinite());
  EXPECT_TRUE(scene.T_world_obj.allFinite());
  EXPECT_DOUBLE_EQ(scene.T_world_base(3, 3), 1.0);
  EXPECT_THROW(LoadScene(ResolveScenePath("no_such_scene")), InputError);
}

// Mutated scene files (issue 19): the shipped scene cut short, bits flipped, numbers made huge,
// negative, non-finite or non-numeric; each loads or gives an error naming the file.
TEST(LoadScene, MutatedFilesLoadOrNameTheFile) {
  const std::string dir = ::testing::TempDir();
  const testing::MutationTally tally = testing::RunMutations(
      ResolveScenePath("panda_table"), dir + "/mutated_scene.json", 300, [](const std::string& p) {
        LoadScene(p);
      });
  EXPECT_GT(tally.refused, 30);
  EXPECT_GT(tally.accepted, 10);
}

}  // namespace
}  // namespace gf
