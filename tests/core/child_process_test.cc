#include "core/child_process.h"

#include "core/errors.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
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
