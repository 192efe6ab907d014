#include "core/parallel.h"

#include "core/file_utils.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <stdexcept>
#include <string>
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

// Tasks of a Slurm array on several nodes can share a pid and an output folder: the temporary
// names the host as well as the process, and two writers in one process differ too.
TEST(AtomicFile, TemporaryNamesHostProcessAndCall) {
  const std::string path = ::testing::TempDir() + "/atomic_file_test/options.json";
  const AtomicFile a(path), b(path);
  EXPECT_NE(a.temp_path(), b.temp_path());
  char host[256] = {};
  ASSERT_EQ(gethostname(host, sizeof host - 1), 0);
  const std::string name = std::filesystem::path(a.temp_path()).filename().string();
  EXPECT_EQ(name.rfind(".options.json.tmp.", 0), 0u) << name;
  EXPECT_NE(name.find(std::to_string(getpid())), std::string::npos) << name;
  std::string tag;
  for (const char* c = host; *c != '\0'; ++c) tag += std::isalnum(*c) || *c == '-' ? *c : '_';
  EXPECT_NE(name.find("." + tag + "."), std::string::npos) << name;
}

}  // namespace
}  // namespace gf
