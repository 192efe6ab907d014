#include "core/child_process.h"

#include "core/errors.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <new>
#include <stdexcept>

namespace gf {
namespace {

std::string ErrorOf(const std::function<std::string()>& work, double timeout = 30.0) {
  try {
    RunInChildProcess(work, timeout, "thing.obj");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(RunInChildProcess, ReturnsTheChildsBytesLargeOnesIncluded) {
  EXPECT_EQ(RunInChildProcess([] { return std::string("mesh"); }, 30.0, "a"), "mesh");
  const std::string big(20 << 20, 'x');  // larger than any pipe buffer
  EXPECT_EQ(RunInChildProcess([&] { return big; }, 30.0, "a"), big);
  EXPECT_EQ(RunInChildProcess([] { return std::string(); }, 30.0, "a"), "");
}

// With a memory headroom the child cannot allocate beyond it (3 GiB against 1 GiB here), and the
// failure is an error naming the file; without one the same allocation succeeds.
TEST(RunInChildProcess, MemoryHeadroomStopsAHugeAllocation) {
  const auto allocate = []() -> std::string {
    void* block = std::malloc(size_t(3) << 30);  // untouched: no memory used if it succeeds
    if (block == nullptr) throw std::bad_alloc();
    std::free(block);
    return "allocated";
  };
  try {
    RunInChildProcess(allocate, 30.0, "thing.h5", kReaderMemoryHeadroomBytes);
    ADD_FAILURE() << "the child allocated 3 GiB with 1 GiB of headroom";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("thing.h5", 0), 0u) << e.what();
  }
#if !defined(__SANITIZE_ADDRESS__)  // ASan refuses allocations above 1 GiB (make sanitize)
  EXPECT_EQ(RunInChildProcess(allocate, 30.0, "thing.h5"), "allocated");
#endif
  // A small read is unaffected.
  EXPECT_EQ(
      RunInChildProcess(
          [] { return std::string(1 << 20, 'x'); }, 30.0, "thing.h5", kReaderMemoryHeadroomBytes)
          .size(),
      size_t(1) << 20);
}

TEST(RunInChildProcess, TurnsErrorsCrashesAndHangsIntoInputErrors) {
  EXPECT_EQ(ErrorOf([]() -> std::string { throw std::runtime_error("thing.obj: bad face"); }),
            "thing.obj: bad face");
  const std::string crashed = ErrorOf([]() -> std::string { std::abort(); });
  EXPECT_NE(crashed.find("thing.obj: the reader crashed"), std::string::npos) << crashed;
  EXPECT_NE(crashed.find("signal 6"), std::string::npos) << crashed;
  const std::string hung = ErrorOf(
      []() -> std::string {
        for (;;) ::pause();
      },
      0.5);
  EXPECT_NE(hung.find("did not finish within"), std::string::npos) << hung;
  const std::string quit = ErrorOf([]() -> std::string { _exit(3); });
  EXPECT_NE(quit.find("ended without a result (exit status 3)"), std::string::npos) << quit;
}

}  // namespace
}  // namespace gf
