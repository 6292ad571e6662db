#include "toolframe/core/json.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "common/test_util.h"
#include "toolframe/core/error.h"

namespace toolframe {
namespace {

using toolframe::testing::CatchInputError;

TEST(JsonPointer, EscapesTildeAndSlash) {
  EXPECT_EQ(JsonPointerAppend("", "a/b"), "/a~1b");
  EXPECT_EQ(JsonPointerAppend("/x", "m~n"), "/x/m~0n");
  EXPECT_EQ(JsonPointerAppend("/frames", "3"), "/frames/3");
}

TEST(ParseJsonStrict, RejectsEmptyAndWhitespaceOnly) {
  for (const char* text : {"", "  \n\t "}) {
    const InputError e = CatchInputError([&] { ParseJsonStrict(text, "m.json"); });
    EXPECT_EQ(e.file(), "m.json");
    EXPECT_NE(e.reason().find("empty"), std::string::npos);
  }
}

TEST(ParseJsonStrict, SyntaxErrorNamesLineAndColumn) {
  const InputError e =
      CatchInputError([] { ParseJsonStrict("{\n  \"a\": 1,\n  \"b\" 2\n}", "m.json"); });
  EXPECT_NE(e.reason().find("line 3"), std::string::npos) << e.what();
  EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos);
}

TEST(ParseJsonStrict, RejectsDuplicateKeysWithPointer) {
  const InputError top = CatchInputError([] { ParseJsonStrict(R"({"a": 1, "a": 2})", "m.json"); });
  EXPECT_EQ(top.pointer(), "");
  EXPECT_NE(top.reason().find("duplicate key \"a\""), std::string::npos);

  const InputError nested = CatchInputError([] {
    ParseJsonStrict(
        R"({"frames": [{"id": "0"}, {"id": "1", "files": {"left": "x", "left": "y"}}]})", "m.json");
  });
  EXPECT_EQ(nested.pointer(), "/frames/1/files");
}

TEST(ParseJsonStrict, NumberOverflowIsAnInputErrorNotACrash) {
  // nlohmann reports 1e400 as out_of_range, not parse_error; both must become InputError.
  const InputError e = CatchInputError([] { ParseJsonStrict("[1e400]", "m.json"); });
  EXPECT_NE(e.reason().find("overflow"), std::string::npos) << e.what();
}

TEST(ParseJsonStrict, AcceptsSameKeyInSiblingObjects) {
  const nlohmann::json j = ParseJsonStrict(R"([{"a": 1}, {"a": 2}, [{"a": 3}]])", "m.json");
  EXPECT_EQ(j[2][0]["a"], 3);
}

TEST(JsonView, TypedAccessorsNameThePointer) {
  const nlohmann::json j = ParseJsonStrict(
      R"({"s": "x", "n": 1.5, "i": 3, "b": true, "v": [1, 2, 3], "m": [1, 2], "o": {"k": null}})",
      "f.json");
  const JsonView root(j, "f.json");
  EXPECT_EQ(root.At("s").String(), "x");
  EXPECT_DOUBLE_EQ(root.At("n").Number(), 1.5);
  EXPECT_EQ(root.At("i").Integer(), 3);
  EXPECT_TRUE(root.At("b").Bool());
  EXPECT_EQ(root.At("v").Vector3(), Eigen::Vector3d(1, 2, 3));
  EXPECT_TRUE(root.At("o").At("k").IsNull());

  EXPECT_EQ(CatchInputError([&] { root.At("missing"); }).pointer(), "/missing");
  EXPECT_EQ(CatchInputError([&] { root.At("s").Number(); }).pointer(), "/s");
  EXPECT_EQ(CatchInputError([&] { root.At("n").Integer(); }).pointer(), "/n");
  EXPECT_EQ(CatchInputError([&] { root.At("m").Matrix4RowMajor(); }).pointer(), "/m");
  EXPECT_EQ(CatchInputError([&] { root.At("v").At(1).String(); }).pointer(), "/v/1");
  EXPECT_NE(CatchInputError([&] { root.At("m").Vector3(); }).reason().find("expected 3 numbers"),
            std::string::npos);
}

TEST(JsonView, MatrixIsRowMajor) {
  nlohmann::json j = nlohmann::json::array();
  for (int i = 0; i < 16; ++i) j.push_back(i);
  const Eigen::Matrix4d m = JsonView(j, "f").Matrix4RowMajor();
  EXPECT_EQ(m(0, 3), 3.0);
  EXPECT_EQ(m(3, 0), 12.0);
}

}  // namespace
}  // namespace toolframe
