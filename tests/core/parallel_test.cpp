// ParallelFor and ForEachJsonLine.
#include "toolframe/core/parallel.h"

#include <gtest/gtest.h>

#include <atomic>
#include <nlohmann/json.hpp>
#include <vector>

#include "common/test_util.h"
#include "toolframe/core/error.h"
#include "toolframe/core/json.h"

namespace toolframe {
namespace {

TEST(ParallelFor, EveryIndexOnceForAnyThreadCount) {
  for (const int threads : {0, 1, 2, 7}) {
    for (const std::size_t n : {std::size_t{0}, std::size_t{1}, std::size_t{1000}}) {
      std::vector<std::atomic<int>> seen(n);
      ParallelFor(n, threads, [&](std::size_t i) { ++seen[i]; });
      for (std::size_t i = 0; i < n; ++i) EXPECT_EQ(seen[i].load(), 1) << threads << " " << i;
    }
  }
}

TEST(ForEachJsonLine, ValuesWithTheirLineNumbersAndErrorsNamingTheLine) {
  testing::TempDir tmp;
  testing::WriteText(tmp.path() / "a.jsonl", "{\"a\": 1}\n\n  \n[2]\n");
  std::vector<std::size_t> lines;
  ForEachJsonLine(tmp.path() / "a.jsonl", [&](const nlohmann::json& j, std::size_t line) {
    lines.push_back(line);
    EXPECT_FALSE(j.is_null());
  });
  EXPECT_EQ(lines, (std::vector<std::size_t>{1, 4}));
  testing::WriteText(tmp.path() / "b.jsonl", "{\"a\": 1}\n{oops\n");
  try {
    ForEachJsonLine(tmp.path() / "b.jsonl", [](const nlohmann::json&, std::size_t) {});
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("line 2"), std::string::npos) << e.what();
  }
  EXPECT_THROW(
      ForEachJsonLine(tmp.path() / "none.jsonl", [](const nlohmann::json&, std::size_t) {}),
      InputError);
}

}  // namespace
}  // namespace toolframe
