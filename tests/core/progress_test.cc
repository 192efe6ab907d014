#include "core/progress.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <thread>
#include <vector>

namespace gf {
namespace {

TEST(FormatDuration, SecondsMinutesHours) {
  EXPECT_EQ(FormatDuration(12.34), "12.3s");
  EXPECT_EQ(FormatDuration(65.0), "1:05");
  EXPECT_EQ(FormatDuration(3723.0), "1:02:03");
  EXPECT_EQ(FormatDuration(-1.0), "?");
}

TEST(ProgressBar, CountsFromManyThreadsAndPrintsOneFinalLine) {
  // Under ctest stderr is not a terminal: a short run prints only its final line.
  testing::internal::CaptureStderr();
  {
    ProgressBar bar("work", 4000);
    std::vector<std::thread> threads;
    for (int t = 0; t < 4; ++t) {
      threads.emplace_back([&] {
        for (int i = 0; i < 1000; ++i) bar.Advance();
      });
    }
    for (std::thread& t : threads) t.join();
    bar.Finish();
    bar.Finish();  // once only
  }                // and not again from the destructor
  const std::string out = testing::internal::GetCapturedStderr();
  EXPECT_EQ(out.rfind("work 4000/4000 (100%)", 0), 0u) << out;
  EXPECT_EQ(out.find("ETA"), std::string::npos) << out;
  EXPECT_EQ(std::count(out.begin(), out.end(), '\n'), 1) << out;
}

TEST(ProgressBar, DisabledPrintsNothing) {
  testing::internal::CaptureStderr();
  {
    ProgressBar bar("quiet", 10, false);
    bar.Advance(10);
  }
  EXPECT_EQ(testing::internal::GetCapturedStderr(), "");
}

TEST(SecondsSince, MeasuresElapsedTime) {
  const auto start = std::chrono::steady_clock::now();
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  const double seconds = SecondsSince(start);
  EXPECT_GE(seconds, 0.019);
  EXPECT_LT(seconds, 5.0);
}

}  // namespace
}  // namespace gf
