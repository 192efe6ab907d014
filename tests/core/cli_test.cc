#include "core/cli.h"

#include "core/errors.h"
#include "core/options.h"

#include <gtest/gtest.h>

#include <stdexcept>
#include <vector>

namespace gf {
namespace {

struct Args {
  explicit Args(std::vector<std::string> words) : words_(std::move(words)) {
    for (const std::string& w : words_) argv_.push_back(w.c_str());
  }
  int argc() const { return static_cast<int>(argv_.size()); }
  const char* const* argv() const { return argv_.data(); }

 private:
  std::vector<std::string> words_;
  std::vector<const char*> argv_;
};

// Runs gf-test with one option --count and a body that returns `code` or throws `what`.
int RunTestProgram(const Args& args, int* count, const std::function<int()>& body) {
  return RunCommandLine(
      "gf-test",
      "a test program",
      args.argc(),
      args.argv(),
      1,
      [&](OptionRegistry* r) { r->Add("count", count, "a count"); },
      body);
}

TEST(RunCommandLine, ParsesTheOptionsThenReturnsTheRunsExitCode) {
  int count = 1;
  int seen = -1;
  EXPECT_EQ(RunTestProgram(Args({"gf-test", "--count", "7"}),
                           &count,
                           [&] {
                             seen = count;
                             return 3;
                           }),
            3);
  EXPECT_EQ(seen, 7);
}

TEST(RunCommandLine, HelpPrintsTheOptionsAndDoesNotRun) {
  int count = 1;
  bool ran = false;
  testing::internal::CaptureStdout();
  const int code = RunTestProgram(Args({"gf-test", "--help"}), &count, [&] {
    ran = true;
    return 0;
  });
  const std::string help = testing::internal::GetCapturedStdout();
  EXPECT_EQ(code, 0);
  EXPECT_FALSE(ran);
  EXPECT_NE(help.find("--count"), std::string::npos) << help;
  EXPECT_NE(help.find("a count"), std::string::npos) << help;
}

TEST(RunCommandLine, BadOptionsExit2AndOtherErrorsExit1) {
  int count = 1;
  bool ran = false;
  const auto body = [&] {
    ran = true;
    return 0;
  };
  EXPECT_EQ(RunTestProgram(Args({"gf-test", "--no_such_option", "1"}), &count, body), 2);
  EXPECT_EQ(RunTestProgram(Args({"gf-test", "--count", "seven"}), &count, body), 2);
  EXPECT_FALSE(ran);
  // An OptionError from the run (a Check()) is a bad option too; anything else is a failure.
  EXPECT_EQ(RunTestProgram(
                Args({"gf-test"}), &count, []() -> int { throw OptionError("option 'x': bad"); }),
            2);
  EXPECT_EQ(
      RunTestProgram(Args({"gf-test"}), &count, []() -> int { throw InputError("a.h5: broken"); }),
      1);
  EXPECT_EQ(
      RunTestProgram(Args({"gf-test"}), &count, []() -> int { throw std::runtime_error("disk"); }),
      1);
}

}  // namespace
}  // namespace gf
