#include "toolframe/core/progress.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <thread>
#include <vector>

namespace toolframe {
namespace {

// Redirected output (a file, a pipe, CI logs) must stay free of progress bars.
TEST(Progress, WritesNothingWhenTheStreamIsNotATerminal) {
  std::FILE* file = std::tmpfile();
  ASSERT_NE(file, nullptr);
  {
    Progress progress("work", 1000, file);
    EXPECT_FALSE(progress.active());
    std::vector<std::thread> workers;
    for (int t = 0; t < 4; ++t) {
      workers.emplace_back([&] {
        for (int i = 0; i < 250; ++i) progress.Advance();
      });
    }
    for (std::thread& w : workers) w.join();
    progress.Finish();
  }
  EXPECT_EQ(std::ftell(file), 0L);
  std::fclose(file);
}

TEST(Progress, DisabledIsInactiveEvenOnAnyStream) {
  Progress progress("work", 10, stderr, /*enabled=*/false);
  EXPECT_FALSE(progress.active());
}

}  // namespace
}  // namespace toolframe
