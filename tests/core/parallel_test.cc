#include "core/parallel.h"

#include "core/file_utils.h"

#include <gtest/gtest.h>

#include <atomic>
#include <cstdio>
#include <stdexcept>
#include <vector>

namespace gf {
namespace {

TEST(ParallelFor, VisitsEveryItemOnce) {
  for (int threads : {1, 2, 4}) {
    std::vector<std::atomic<int>> visits(1000);
    ParallelFor(visits.size(), threads, [&](size_t i, int thread) {
      ASSERT_LT(thread, threads);
      ++visits[i];
    });
    for (const auto& v : visits) EXPECT_EQ(v.load(), 1);
  }
}

TEST(ParallelFor, RethrowsTheFirstError) {
  EXPECT_THROW(ParallelFor(100,
                           2,
                           [](size_t i, int) {
                             if (i == 17) throw std::runtime_error("item 17");
                           }),
               std::runtime_error);
}

TEST(AtomicFile, LeavesNothingWithoutCommit) {
  const std::string dir = ::testing::TempDir() + "/atomic_file_test";
  CreateDirectories(dir);
  const std::string path = dir + "/out.txt";
  std::remove(path.c_str());
  {
    AtomicFile file(path);
    WriteFileAtomically(file.temp_path(), "partial");
  }
  EXPECT_FALSE(FileExists(path));
  WriteFileAtomically(path, "done");
  EXPECT_EQ(ReadFileToString(path), "done");
  EXPECT_EQ(LowerExtension("a/b.OBJ"), "obj");
  EXPECT_EQ(LowerExtension("a/b"), "");
}

}  // namespace
}  // namespace gf
