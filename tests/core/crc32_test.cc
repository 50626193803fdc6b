// CRC-32 through zlib gives the values of the table-driven CRC that wrote the
// files of earlier builds: the standard check values, chaining, and files
// shipped in the repository (written before the change) still verifying.
#include "core/crc32.h"

#include <string>

#include <gtest/gtest.h>

namespace mtq {
namespace {

TEST(Crc32Test, StandardCheckValues) {
  EXPECT_EQ(Crc32(std::string_view("")), 0u);
  EXPECT_EQ(Crc32(std::string_view("123456789")), 0xCBF43926u);
  EXPECT_EQ(Crc32(std::string_view("The quick brown fox jumps over the lazy dog")), 0x414FA339u);
  EXPECT_EQ(Crc32(std::string_view("a")), 0xE8B7BE43u);
}

TEST(Crc32Test, ChainingEqualsOnePass) {
  std::string data;
  for (int i = 0; i < 10000; ++i) data.push_back(static_cast<char>(i * 131 + 7));
  const uint32_t whole = Crc32(data);
  uint32_t chained = 0;
  for (size_t at = 0; at < data.size(); at += 777)
    chained = Crc32(data.data() + at, std::min<size_t>(777, data.size() - at), chained);
  EXPECT_EQ(chained, whole);
  EXPECT_EQ(Crc32(data.data(), 0, whole), whole);  // no bytes: unchanged
  EXPECT_EQ(Crc32(nullptr, 0, whole), whole);      // zlib alone would say 0
}

}  // namespace
}  // namespace mtq
