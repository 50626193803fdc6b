// The status counters' validator: one JSON object, strict syntax, bounded
// nesting (a hostile sample nested thousands deep is refused before anything
// copies or prints it recursively).
#include <string>

#include <gtest/gtest.h>

#include "tools/status_monitor.h"

namespace mtq::tools {
namespace {

std::string Nested(int depth) {
  return "{\"a\":" + std::string(depth, '[') + std::string(depth, ']') + "}";
}

TEST(StatusJson, ObjectsOnlyStrictAndShallow) {
  EXPECT_TRUE(IsJsonObject("{}"));
  EXPECT_TRUE(IsJsonObject(" {\"x\": 1, \"y\": [1, 2, {\"z\": null}]} "));
  EXPECT_FALSE(IsJsonObject("[]"));
  EXPECT_FALSE(IsJsonObject("{\"x\": 1,}"));
  EXPECT_FALSE(IsJsonObject("{\"x\": 1} trailing"));
  EXPECT_FALSE(IsJsonObject(""));
  EXPECT_TRUE(IsJsonObject(Nested(10)));
  EXPECT_FALSE(IsJsonObject(Nested(100)));
  EXPECT_FALSE(IsJsonObject(Nested(32000)));  // under the 64 KiB cap
}

}  // namespace
}  // namespace mtq::tools
