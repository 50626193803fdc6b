#include "replay_server/table.h"

#include <gtest/gtest.h>

#include "tests/common/batches.h"

namespace mtq::replay {
namespace {

using testing::MakeBatch;
using testing::RowsEqualBitwise;

TEST(TableTest, InsertAndGetRoundTrip) {
  Table table(10);
  const Batch in = MakeBatch(4, 2, 100.f, true);
  for (int i = 0; i < in.size; ++i) EXPECT_FALSE(table.Insert(RowOf(in, i)));
  EXPECT_EQ(table.size(), 4);
  EXPECT_EQ(table.inserted(), 4u);
  Batch out;
  out.Resize(4);
  out.prior_q.resize(4);
  for (int i = 0; i < 4; ++i) table.Get(i, &out, i);
  for (int i = 0; i < 4; ++i) EXPECT_TRUE(RowsEqualBitwise(in, i, out, i));
  EXPECT_EQ(out.prior_q, in.prior_q);
}

TEST(TableTest, FifoEvictsOldestAtCapacity) {
  Table table(3);
  const Batch in = MakeBatch(5, 0, 0.f);
  int evicted = 0;
  for (int i = 0; i < 5; ++i) evicted += table.Insert(RowOf(in, i));
  EXPECT_EQ(evicted, 2);
  EXPECT_EQ(table.size(), 3);
  EXPECT_EQ(table.first_ordinal(), 2u);
  Batch out;
  out.Resize(3);
  for (int i = 0; i < 3; ++i) table.Get(i, &out, i);
  // oldest first: items 2, 3, 4 survive
  for (int i = 0; i < 3; ++i) EXPECT_TRUE(RowsEqualBitwise(in, i + 2, out, i)) << i;
}

TEST(TableTest, GetOutOfRangeThrows) {
  Table table(2);
  Batch out;
  out.Resize(1);
  EXPECT_THROW(table.Get(0, &out, 0), std::out_of_range);
  EXPECT_THROW(Table(0), std::invalid_argument);
}

TEST(TableTest, NoPriorQInSourceReadsZero) {
  Table table(2);
  const Batch in = MakeBatch(1, 0, 0.f, false);
  table.Insert(RowOf(in, 0));
  EXPECT_EQ(table.View(0).prior_q, 0.f);
}

}  // namespace
}  // namespace mtq::replay
